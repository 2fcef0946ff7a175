"""The suspension on the drum as the bench's `Plant` (drive_sim.plant_api).

The drive's output frequency sets the drum speed (16.1 Hz per drum Hz, slip left
out, as in the stand-in). What the suspension does comes back as load and heat:
- the tire's longitudinal force (its tilted normal force on the cams plus rolling
  resistance) times the drum radius loads the drum; with the drum's inertia and
  bearing friction (`drive_sim.inertial_load`) it is reflected through the gear to
  the motor, so the drive's current and power move with the bumps. The drum speed
  is imposed (no slip), so the road torque is passed through a first-order lag
  `road_torque_tau_s` standing for what the drum's inertia against the motor's
  slip stiffness does to a 30 ms bump pulse (J_drum / (k_slip·n²) ≈ 0.14 s);
- the damper's dissipated power F·v and its seal friction heat its oil (what the
  tire dissipates heats the tire, not the damper); oil and damper body are two
  lumped heat capacities, the body cools to the air with a conductance that the
  air-stream valve and the fan outlet raise; the motor casing warms with its
  copper losses and cools faster with the motor fan.

Thermocouple channels (document this on the bench!): 0 damper oil, 1 damper
body, 2 bench air (ambient), 3 motor casing.

Two modes:
- "stepped": the suspension kernel runs continuously behind the drive at its own
  0.1 ms step (exact, about real time ×50 for the point tire);
- "tabulated" (default): for each drum speed (in bins of `speed_bin_kmh`) the
  steady per-revolution response is simulated once, after `warmup_s` of settling
  from equilibrium, and tabulated over the drum angle as cumulative damper heat and
  cumulative ∫F_x dθ. Any step then takes the exact average over the angle it
  covered. It gives up transients between speeds (a speed change jumps to the new
  steady response), slow drifts inside the suspension (e.g. temperature fade
  acting back on the damping), and revolution-to-revolution variation.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from drive_sim.inertial_load import InertialLoadConfig, gear_ratio
from drive_sim.plant import quarter_car as qc
from drive_sim.plant.config import Effects, RunConfig, load_run
from drive_sim.plant.params import initial_state, pack
from drive_sim.plant.simulate import DEFAULT_DT_S, simulate
from rig.constants import KMH_PER_DRUM_HZ, SUPPLY_HZ_PER_DRUM_HZ
from drive_sim.plant_api import PlantState, Relays

DEFAULT_RUN = Path(__file__).parent / "examples" / "quarter_car.yaml"
DEFAULT_EFFECTS = Effects(wheel_lift={})
"""With the default run: the bench's tire cannot pull on the drum."""
TABLE_POINTS = 720
MIN_DYNAMIC_KMH = 1.0
"""Below this the suspension is taken as still (rolling resistance only)."""
MAX_THERMAL_STEP_S = 2.0


class DrumThermal(BaseModel):
    """Lumped thermal constants (inferred for a bicycle-size damper and a ~4 kW motor)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    ambient_c: float = 22.0
    oil_J_per_K: float = Field(default=400.0, gt=0)
    body_J_per_K: float = Field(default=600.0, gt=0)
    oil_body_W_per_K: float = Field(default=4.0, ge=0)
    body_air_W_per_K: float = Field(default=0.8, ge=0)
    """Natural cooling of the damper body [W/K]."""
    air_stream_W_per_K: float = Field(default=2.0, ge=0)
    """Extra body cooling with the 24 VDC air stream (%Q0.0) [W/K]."""
    fan_W_per_K: float = Field(default=4.0, ge=0)
    """Extra body cooling with the 230 VAC fan outlet (%Q0.1) [W/K]."""
    motor_J_per_K: float = Field(default=20000.0, gt=0)
    motor_W_per_K: float = Field(default=5.0, ge=0)
    motor_fan_W_per_K: float = Field(default=15.0, ge=0)
    """Extra motor-casing cooling with the motor fan (%Q0.2) [W/K]."""
    motor_idle_W: float = Field(default=40.0, ge=0)
    """Iron and fan losses while the motor turns [W]."""
    motor_copper_W_per_Nm2: float = Field(default=0.5, ge=0)
    """Copper losses per squared motor torque [W/(N·m)²]."""


class _Table:
    """Steady response over one drum revolution at one speed, cumulative in angle.

    Uniform angle grid, held as Python lists: a step reads it four times, and a
    plain-float lookup is ten times cheaper than numpy on scalars.
    """

    def __init__(self, heat_J: np.ndarray, fx_integral_N_rad: np.ndarray):
        self.energy = heat_J.tolist()
        self.fx = fx_integral_N_rad.tolist()
        self.d_theta = 2 * math.pi / (len(self.energy) - 1)

    def energy_between(self, a: float, b: float) -> float:
        return self._at(self.energy, b) - self._at(self.energy, a)

    def fx_between(self, a: float, b: float) -> float:
        return self._at(self.fx, b) - self._at(self.fx, a)

    def _at(self, cum: list[float], x: float) -> float:
        """∫ from angle 0 to x (any number of revolutions) of the tabulated quantity."""
        whole, part = divmod(x, 2 * math.pi)
        pos = part / self.d_theta
        i = min(int(pos), len(cum) - 2)
        frac = pos - i
        return whole * cum[-1] + cum[i] + frac * (cum[i + 1] - cum[i])


def inertial_torque_nm(alpha: float, omega: float, c: InertialLoadConfig) -> float:
    """`drive_sim.inertial_load.load_torque_motor_nm` for plain floats [N·m at the motor].

    Same equation, (J_d·α + b·ω + T_c·sign ω)/n + J_m·n·α; that one is vectorised
    and costs ~10 µs per scalar call, which a 10 ms plant step cannot afford.
    """
    n = gear_ratio(c.pole_pairs)
    sign = (omega > 0) - (omega < 0)
    at_drum = c.drum_inertia_kgm2 * alpha + c.viscous_nm_per_rad_s * omega + c.coulomb_nm * sign
    return at_drum / n + c.motor_inertia_kgm2 * n * alpha


class SuspensionKernel:
    """The suspension of a run on the drum, advanced by its kernel (`quarter_car.integrate`) one
    coupling step at a time: the bench plant's stepped mode and the exported FMU both run this,
    so the two cannot differ.

    A step shorter than the kernel's `dt_ns` is carried over to the next. After a step, `travel_m`
    [m] and `tire_force_N` [N] are the last kernel step's, `tire_fx_N` [N] the step's mean.
    """

    def __init__(self, packed, radius_m: float, dt_ns: int) -> None:
        self.packed, self.radius_m, self.dt_ns = packed, radius_m, dt_ns
        self.y, self.jprev = initial_state(packed)
        self.carry_ns = 0
        self.travel_m = self.tire_force_N = self.tire_fx_N = 0.0

    def advance(self, dt_ns: int, angle_rad: float, v_surface: float) -> tuple[float, float | None]:
        """(damper and seal-friction heat [J], mean longitudinal tire force [N], None if no kernel
        step fell in `dt_ns`) with the drum at `angle_rad` [rad] at the start, its surface at `v_surface` [m/s]."""
        total = dt_ns + self.carry_ns
        n = total // self.dt_ns
        self.carry_ns = total - n * self.dt_ns
        if n == 0:
            return 0.0, None
        y = self.y
        p = self.packed.p.copy()
        p[qc.P_V_ROAD] = v_surface
        p[qc.P_S_START] = angle_rad * self.radius_m
        before = y[qc.Y_E_DAMP] + y[qc.Y_E_FRIC]
        rows = np.empty((n, qc.O_SIZE))
        args = (p,) + self.packed.args()[1:]
        qc.integrate(y, *args, self.jprev, 0, n, self.dt_ns, 1, rows)
        after = y[qc.Y_E_DAMP] + y[qc.Y_E_FRIC]
        self.travel_m, self.tire_force_N = float(rows[-1, qc.O_TRAVEL]), float(rows[-1, qc.O_TIRE_F])
        self.tire_fx_N = float(rows[:, qc.O_TIRE_FX].mean())
        return float(after - before), self.tire_fx_N


class DrumPlant:
    """A `Plant`: the suspension of `run` on the drum, behind the drive.

    run: a RunConfig or run-file path (default: the SPEC quarter car, with
    `DEFAULT_EFFECTS`); broken: thermocouple channels (0-3) whose wire is broken
    (read as None).
    """

    def __init__(self, run: RunConfig | str | Path | None = None,
                 mode: Literal["tabulated", "stepped"] = "tabulated",
                 effects: Effects | dict | None = None,
                 mechanics: InertialLoadConfig | None = None, thermal: DrumThermal | None = None,
                 broken: tuple[int, ...] = (), t0_ns: int = 0, speed_bin_kmh: float = 0.5,
                 warmup_s: float = 0.5, road_torque_tau_s: float = 0.14,
                 dt_s: float = DEFAULT_DT_S) -> None:
        if mode not in ("tabulated", "stepped"):
            raise ValueError(f"mode must be 'tabulated' or 'stepped', got {mode!r}")
        if run is None:
            run = load_run(DEFAULT_RUN)
            effects = DEFAULT_EFFECTS if effects is None else effects
        elif not isinstance(run, RunConfig):
            run = load_run(run)
        if isinstance(effects, dict):
            effects = Effects.model_validate(effects)
        self.run, self.mode, self.effects = run, mode, effects
        self.mechanics = mechanics or InertialLoadConfig()
        self.thermal = thermal or DrumThermal()
        self.broken = frozenset(broken)
        self.speed_bin_kmh, self.warmup_s = speed_bin_kmh, warmup_s
        self.road_torque_tau_s = road_torque_tau_s
        self.road_torque_nm = 0.0
        self.dt_ns = int(round(dt_s * 1e9))
        self.t_ns = t0_ns
        self.drum_hz = 0.0
        self.angle_rad = 0.0
        amb = self.thermal.ambient_c
        self.oil_c = self.body_c = self.motor_c = amb
        self.damper_heat_J = 0.0
        self.damper_power_W = 0.0
        self.tire_fx_N = 0.0
        self._tables: dict[int, _Table] = {}
        self._packed = pack(run, effects)
        self._n_eq = float(self._packed.p[qc.P_N_EQ])
        self._rolling = float(self._packed.p[qc.P_ROLLING])
        self._kernel = SuspensionKernel(self._packed, run.drum.radius_m, self.dt_ns) if mode == "stepped" else None

    # --- suspension response ----------------------------------------------------
    def prepare(self, max_speed_kmh: float) -> None:
        """Build every speed bin's table up to `max_speed_kmh` now (and compile the kernel).

        In real time a table built on first use would stall the scan that needs it;
        a real-time caller prepares the speeds it will pass through before the clock starts.
        """
        if self.mode == "tabulated":
            for k in range(1, int(math.ceil(max_speed_kmh / self.speed_bin_kmh)) + 2):
                v = k * self.speed_bin_kmh
                if v >= MIN_DYNAMIC_KMH:
                    self._table(v)

    def compile(self) -> None:
        """Compile the kernels the tables need now, by building the lowest speed bin's table.

        numba compiles them on the first run after an install (some 20 s) and loads them from its
        cache later; done here, that wait comes before the run, where it can be announced.
        """
        if self.mode == "tabulated":
            self._table(MIN_DYNAMIC_KMH)

    def _table(self, speed_kmh: float) -> _Table:
        key = int(round(speed_kmh / self.speed_bin_kmh))
        if key not in self._tables:
            v_kmh = key * self.speed_bin_kmh
            rev_s = KMH_PER_DRUM_HZ / v_kmh
            run = self.run.model_copy(update={"drum": self.run.drum.model_copy(update={"speed_kmh": v_kmh})})
            res = simulate(run, self.warmup_s + rev_s, effects=self.effects, dt_s=self.dt_ns * 1e-9)
            last = res.t >= self.warmup_s - 1e-12
            theta = res.drum_angle[last] - res.drum_angle[last][0]
            heat = res.energy_damper[last] + res.energy_friction[last]
            energy = heat - heat[0]
            fx = res.tire_fx[last]
            fx_int = np.concatenate(([0.0], np.cumsum(0.5 * (fx[1:] + fx[:-1]) * np.diff(theta))))
            grid = np.linspace(0.0, 2 * math.pi, TABLE_POINTS + 1)
            # Close the revolution: the cumulative values at 2π are one revolution's totals.
            theta_c = np.append(theta, 2 * math.pi)
            e_rev = energy[-1] + (energy[-1] - energy[-2]) * (2 * math.pi - theta[-1]) / (theta[-1] - theta[-2])
            f_rev = fx_int[-1] + fx[-1] * (2 * math.pi - theta[-1])
            self._tables[key] = _Table(np.interp(grid, theta_c, np.append(energy, e_rev)),
                                       np.interp(grid, theta_c, np.append(fx_int, f_rev)))
        return self._tables[key]

    def _advance_tabulated(self, a: float, b: float, speed_kmh: float) -> tuple[float, float]:
        """(damper heat [J], mean longitudinal force [N]) over the drum angle a..b."""
        if speed_kmh < MIN_DYNAMIC_KMH or b <= a:
            return 0.0, self._rolling * self._n_eq if speed_kmh > 0 else 0.0
        table = self._table(speed_kmh)
        return table.energy_between(a, b), table.fx_between(a, b) / (b - a)

    def _advance_stepped(self, dt_ns: int, v_surface: float) -> tuple[float, float]:
        energy, fx = self._kernel.advance(dt_ns, self.angle_rad, v_surface)
        return energy, self.tire_fx_N if fx is None else fx

    def _suspension(self, dt_ns: int, a: float, b: float, speed_kmh: float, v_surface: float) -> tuple[float, float]:
        """(damper heat [J], mean longitudinal tire force [N]) over a step turning the drum from angle a to b."""
        if self.mode == "stepped":
            return self._advance_stepped(dt_ns, v_surface)
        return self._advance_tabulated(min(a, b), max(a, b), speed_kmh)

    @property
    def travel_m(self) -> float | None:
        """The suspension's travel after the last step [m, compression positive]; None when tabulated."""
        return self._kernel.travel_m if self._kernel is not None else None

    # --- heat -------------------------------------------------------------------
    def _heat(self, dt: float, damper_w: float, motor_torque: float, relays: Relays) -> None:
        th = self.thermal
        g_body = th.body_air_W_per_K + th.air_stream_W_per_K * relays.air_valve + th.fan_W_per_K * relays.fan_outlet
        g_motor = th.motor_W_per_K + th.motor_fan_W_per_K * relays.motor_fan
        motor_w = (th.motor_idle_W if self.drum_hz != 0.0 else 0.0) + th.motor_copper_W_per_Nm2 * motor_torque ** 2
        steps = max(1, math.ceil(dt / MAX_THERMAL_STEP_S))
        h = dt / steps
        for _ in range(steps):
            q_ob = th.oil_body_W_per_K * (self.oil_c - self.body_c)
            self.oil_c += h * (damper_w - q_ob) / th.oil_J_per_K
            self.body_c += h * (q_ob - g_body * (self.body_c - th.ambient_c)) / th.body_J_per_K
            self.motor_c += h * (motor_w - g_motor * (self.motor_c - th.ambient_c)) / th.motor_J_per_K

    # --- the Plant protocol -----------------------------------------------------
    def step(self, t_ns: int, supply_hz: float, relays: Relays) -> PlantState:
        dt_ns = t_ns - self.t_ns
        if dt_ns < 0:
            raise ValueError(f"time went backwards: {t_ns} < {self.t_ns}")
        dt = dt_ns / 1e9
        drum_hz = supply_hz / SUPPLY_HZ_PER_DRUM_HZ
        mean_hz = 0.5 * (drum_hz + self.drum_hz)
        a = self.angle_rad
        b = a + 2 * math.pi * mean_hz * dt
        speed_kmh = abs(mean_hz) * KMH_PER_DRUM_HZ
        energy, fx = self._suspension(dt_ns, a, b, speed_kmh, 2 * math.pi * mean_hz * self.run.drum.radius_m)
        alpha = 2 * math.pi * (drum_hz - self.drum_hz) / dt if dt_ns else 0.0
        self.drum_hz, self.angle_rad, self.t_ns = drum_hz, b, t_ns
        self.damper_heat_J += energy
        self.damper_power_W = energy / dt if dt_ns else 0.0
        self.tire_fx_N = fx if drum_hz != 0.0 else 0.0
        n = gear_ratio(self.mechanics.pole_pairs)
        torque = inertial_torque_nm(alpha, 2 * math.pi * drum_hz, self.mechanics)
        road = math.copysign(self.tire_fx_N * self.run.drum.radius_m / n, drum_hz or 1.0)
        lag = 1.0 - math.exp(-dt / self.road_torque_tau_s) if self.road_torque_tau_s > 0 else 1.0
        self.road_torque_nm += lag * (road - self.road_torque_nm)
        torque += self.road_torque_nm
        self._heat(dt, self.damper_power_W, torque, relays)
        temps = (self.oil_c, self.body_c, self.thermal.ambient_c, self.motor_c)
        readings = temps if not self.broken else tuple(None if i in self.broken else temps[i] for i in range(4))
        return PlantState(t_ns, drum_hz, self.angle_rad / (2 * math.pi), torque, readings)
