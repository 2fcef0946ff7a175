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
    if run.effects.temperature_fade is not None:
        return ("effects.temperature_fade", "is not supported by the life engine "
                "(its damping drifts with the oil temperature, so a revolution never repeats)")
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

    def __init__(self, run: RunConfig, settings: LifeSettings) -> None:
        if (why := unsupported(run)) is not None:
            raise LifeError(f"run file: {why[0]} {why[1]}")
        self.settings = settings
        self.packed = pack(run)
        self.p = self.packed.p.copy()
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

