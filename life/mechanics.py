"""The suspension on the drum, advanced by revolutions and speed ramps on the plant's one kernel.

`drive_sim.plant.quarter_car.integrate` is called exactly as the bench's stepped
`DrumPlant` calls it: the drum speed held constant within a call, the arc position
under the wheel at the call's start in `P_S_START`, so a sequence of calls is one
continuous simulation. A revolution is the whole steps that fit in it plus one
short step for the remainder, so every revolution ends at exactly the same drum
angle and the states at its ends can be compared.

Each call's channel rows become a `Segment`: the samples (one per step, at the
step's start, weighted by the step's length), the energies it dissipated, its
duration, revolutions and mean motor load.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drive_sim.inertial_load import gear_ratio
from drive_sim.plant import quarter_car as qc
from drive_sim.plant.config import RunConfig
from drive_sim.plant.drum_plant import inertial_torque_nm
from drive_sim.plant.params import initial_state, pack
from rig.constants import SUPPLY_HZ_PER_DRUM_HZ
from life.settings import LifeSettings

TWO_PI = 2.0 * math.pi
STATE = (qc.Y_X1, qc.Y_V1, qc.Y_X2, qc.Y_V2, qc.Y_FD)
"""The suspension's state, compared revolution to revolution."""


class LifeError(ValueError):
    """A run or program the life engine cannot take (the message says why)."""


def unsupported(run: RunConfig) -> tuple[str, str] | None:
    """The field of `run` the life engine cannot honour and why, or None.

    Checked by `Mechanics` and by `camdrum sweep` before any task is sent, so a
    configuration the engine would refuse never reaches a worker.
    """
    if run.base is not None:
        return ("base", "is not supported by the life engine (it runs the program's speeds on the drum; "
                "a measured base displacement has no drum)")
    if run.forces:
        return ("forces", "are not supported by the life engine (measured force inputs belong to a "
                "recording's time line, not to the program's rotations)")
    return None


@dataclass
class Segment:
    rows: np.ndarray
    """Kernel output channels (quarter_car.O_*), one row per step, at the step's start."""
    weights_s: np.ndarray
    """Length of each row's step [s]."""
    duration_s: float
    revolutions: float
    energy_damper_J: float
    energy_tire_J: float
    energy_friction_J: float
    turning: bool
    mean_speed_m_per_s: float
    accel_m_per_s2: float
    """Drum surface acceleration during the segment [m/s²] (0 at constant speed)."""
    state_end: np.ndarray
    angle_start_rad: float = 0.0
    """Drum angle at the segment's start [rad since the test began]; the cams sit at s0 / radius."""


class Mechanics:
    """The suspension of `run` on the drum, from static equilibrium and the drum at rest."""

    def __init__(self, run: RunConfig, settings: LifeSettings, slow_fade: bool = True) -> None:
        if (why := unsupported(run)) is not None:
            raise LifeError(f"run file: {why[0]} {why[1]}")
        self.settings = settings
        self.fade = run.effects.temperature_fade if slow_fade else None
        """The damper's own heating (a slow state of the kernel, Y_TEMP) when moved on its own time scale;
        None without a fade, or when the kernel integrates it with the rest (`slow_fade=False`)."""
        self.packed = pack(run)
        self.p = self.packed.p.copy()
        if self.fade is not None:
            # the kernel holds the damper temperature still (an infinite heat capacity); it moves on the
            # slow time scale only, by the exact solution of its equation over the heat each segment gave
            self.p[qc.P_FADE_C] = math.inf
        self.fade_pending = [0.0, 0.0]
        """Damper energy [J] and time [s] since the damper temperature was last moved."""
        self.fade_moves = 0
        self.fade_t_c = float(self.p[qc.P_FADE_T0])
        """The damper temperature [°C] (the slow state). The kernel's Y_TEMP, at which the fast response is
        solved, is set half a move ahead of it: the middle of the stretch it is held for."""
        self.rest = self.packed.args()[1:]
        self.y, self.jprev = initial_state(self.packed)
        self.dt_ns = int(round(settings.dt_s * 1e9))
        self.radius = float(self.p[qc.P_DRUM_R])
        self.circumference = float(self.p[qc.P_CIRC])
        eff = self.packed.effects.speed_error
        self.speed_factor = eff.factor if eff is not None else 1.0
        """The drum turns this much faster than commanded (the speed_error effect)."""
        self.angle = 0.0
        """Drum angle since the start [rad]; revolutions = angle / 2π."""
        self.speed = 0.0
        """Drum surface speed [m/s]."""
        self.n_gear = gear_ratio(settings.mechanics.pole_pairs)
        rate_supply_hz = 50.0 / settings.drive.accel_s_per_50hz
        self.accel = rate_supply_hz / SUPPLY_HZ_PER_DRUM_HZ * self.circumference  # [m/s²]
        self.decel = 50.0 / settings.drive.decel_s_per_50hz / SUPPLY_HZ_PER_DRUM_HZ * self.circumference

    def _fade_after(self, power_w: float, t_s: float) -> float:
        """Damper temperature [°C] after `t_s` at constant dissipation `power_w` (the kernel's Y_TEMP equation,
        C·dT/dt = P − G·(T − T0), solved exactly for constant P)."""
        f, temp = self.fade, self.fade_t_c
        if f.G_W_per_K == 0.0:
            return temp + power_w * t_s / f.C_J_per_K
        t_inf = f.T0_C + power_w / f.G_W_per_K
        return t_inf + (temp - t_inf) * math.exp(-f.G_W_per_K * t_s / f.C_J_per_K)

    def fade_note(self, energy_J: float, duration_s: float, step_K: float) -> None:
        """A simulated segment's heat; moves the damper temperature once it adds up to `step_K`."""
        self.fade_pending[0] += energy_J
        self.fade_pending[1] += duration_s
        if self._pending_change() >= step_K:
            self.fade_settle()

    def _pending_change(self) -> float:
        e, t = self.fade_pending
        return abs(self._fade_after(e / t, t) - self.fade_t_c) if t > 0 else 0.0

    def fade_settle(self) -> None:
        """Move the damper temperature over the heat noted since the last move."""
        e, t = self.fade_pending
        if t > 0:
            self._fade_move(self._fade_after(e / t, t))
        self.fade_pending = [0.0, 0.0]

    def _fade_move(self, new_c: float) -> None:
        # held until the next move, which is about as large as this one: solve at its middle
        self.y[qc.Y_TEMP] = new_c + 0.5 * (new_c - self.fade_t_c)
        self.fade_t_c = new_c
        self.fade_moves += 1

    def fade_blocks(self, energy_J: float, duration_s: float, step_K: float) -> int:
        """How many repeats of a block (its damper energy and duration) move the damper temperature
        by at most `step_K` [K]; very many when it has settled."""
        p, temp = energy_J / duration_s, self.fade_t_c
        per_block = abs(self._fade_after(p, duration_s) - temp)
        if per_block <= 0.0:
            return 1 << 62
        lo, hi = 1, max(1, int(step_K / per_block))
        # the exponential slows down: the count at the first block's rate is a lower bound; grow it
        while abs(self._fade_after(p, 2 * hi * duration_s) - temp) <= step_K and hi < 1 << 40:
            hi *= 2
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if abs(self._fade_after(p, mid * duration_s) - temp) <= step_K:
                lo = mid
            else:
                hi = mid - 1
        return lo

    def fade_advance(self, energy_J: float, duration_s: float, repeats: int) -> None:
        """The damper temperature after `repeats` blocks, the fast state left where it is."""
        self._fade_move(self._fade_after(energy_J / duration_s, repeats * duration_s))

    def surface_speed(self, speed_kmh: float) -> float:
        """Drum surface speed [m/s] for a program speed [km/h]."""
        return speed_kmh / 3.6 * self.speed_factor

    def state(self) -> np.ndarray:
        return self.y[list(STATE)].copy()

    # --- one kernel call ------------------------------------------------------------
    def _integrate(self, v: float, n: int, dt_ns: int) -> np.ndarray:
        self.p[qc.P_V_ROAD] = v
        self.p[qc.P_S_START] = math.fmod(self.angle, TWO_PI) * self.radius
        rows = np.empty((n, qc.O_SIZE))
        qc.integrate(self.y, self.p, *self.rest, self.jprev, 0, n, dt_ns, 1, rows)
        return rows

    def _segment(self, parts: list[tuple[float, int, int]], v_end: float, alpha: float) -> Segment:
        """Run the calls (speed [m/s], steps, step [ns]) one after another, as one segment."""
        e0 = self.y[[qc.Y_E_DAMP, qc.Y_E_TIRE, qc.Y_E_FRIC]].copy()
        rows, weights, angle0, duration = [], [], self.angle, 0.0
        for v, n, dt_ns in parts:
            if n <= 0 or dt_ns <= 0:
                continue
            rows.append(self._integrate(v, n, dt_ns))
            weights.append(np.full(n, dt_ns * 1e-9))
            self.angle += v * n * dt_ns * 1e-9 / self.radius
            duration += n * dt_ns * 1e-9
        rows_a = np.vstack(rows) if rows else np.empty((0, qc.O_SIZE))
        w = np.concatenate(weights) if weights else np.empty(0)
        e1 = self.y[[qc.Y_E_DAMP, qc.Y_E_TIRE, qc.Y_E_FRIC]]
        mean_v = (self.angle - angle0) * self.radius / duration if duration else 0.0
        self.speed = v_end
        return Segment(rows_a, w, duration, (self.angle - angle0) / TWO_PI,
                       float(e1[0] - e0[0]), float(e1[1] - e0[1]), float(e1[2] - e0[2]),
                       mean_v > 0.0, mean_v, alpha, self.state(), angle0)

    def motor_torque(self, v: float, alpha_surface: float) -> float:
        """The drum's inertia and bearings at the motor [N·m], as DrumPlant has them (road load apart)."""
        return inertial_torque_nm(alpha_surface / self.radius, v / self.radius, self.settings.mechanics)

    # --- what the program does ------------------------------------------------------
    def revolution(self, fraction: float = 1.0) -> Segment:
        """`fraction` of a revolution at the present (constant) speed, ending at an exact angle."""
        v = self.speed
        if v <= 0.0:
            raise LifeError("a revolution needs the drum turning")
        t_ns = fraction * self.circumference / v * 1e9
        n = int(t_ns // self.dt_ns)
        rem = int(round(t_ns - n * self.dt_ns))
        target = self.angle + fraction * TWO_PI
        seg = self._segment([(v, n, self.dt_ns), (v, 1, rem)], v, 0.0)
        self.angle = target  # the remainder step was rounded to 1 ns; book the exact angle
        seg.revolutions = fraction
        return seg

    def ramp(self, v_target: float, until_angle: float = math.inf) -> Segment | None:
        """Drive the drum to `v_target` [m/s] at the drive's ramp, as one segment (None if already there).

        The speed is held for `ramp_chunk_s` at a time, at the chunk's mean, so the
        angle comes out exact. Stops early once the drum angle reaches `until_angle`
        (a step whose rotations run out during its ramp): the next step ramps on from there.
        """
        if self.speed == v_target or self.angle >= until_angle:
            return None
        chunk = max(1, int(round(self.settings.ramp_chunk_s * 1e9 / self.dt_ns)))
        h = chunk * self.dt_ns * 1e-9
        rate = self.accel if v_target > self.speed else self.decel
        v0, t, parts = self.speed, 0.0, []
        v, angle = self.speed, self.angle
        while v != v_target and angle < until_angle:
            if abs(v_target - v) <= rate * h:
                # the last chunk: just long enough (whole steps) to reach the target
                n = max(1, int(round(abs(v_target - v) / rate * 1e9 / self.dt_ns)))
                v_end = v_target
            else:
                n, v_end = chunk, v + math.copysign(rate * h, v_target - v)
            parts.append((0.5 * (v + v_end), n, self.dt_ns))
            angle += 0.5 * (v + v_end) * n * self.dt_ns * 1e-9 / self.radius
            t += n * self.dt_ns * 1e-9
            v = v_end
        return self._segment(parts, v, (v - v0) / t)

