"""The drum as a plain inertial load behind the gear stage (no suspension on it).

The motor follows the supply frequency (slip neglected for the motion), so the
drum turns at supply_hz / 16.1. The torque the motor sees is the drum's
inertia times its acceleration plus its bearing friction, reflected through the
gear, plus the motor's own rotor inertia.
"""
from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from rig.constants import SUPPLY_HZ_PER_DRUM_HZ
from drive_sim.plant_api import PlantState, Relays


class InertialLoadConfig(BaseModel):
    """Inferred values: a steel drum shell of about 1.06 m diameter and 160 kg (J = m·r²)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    drum_inertia_kgm2: float = Field(default=45.0, gt=0)
    motor_inertia_kgm2: float = Field(default=0.03, ge=0)
    viscous_nm_per_rad_s: float = Field(default=2.0, ge=0)
    """Drum bearing viscous friction [N·m per rad/s of the drum]."""
    coulomb_nm: float = Field(default=5.0, ge=0)
    """Drum bearing dry friction [N·m at the drum]."""
    pole_pairs: int = Field(default=2, ge=1)
    ambient_c: float = 22.0


def gear_ratio(pole_pairs: int) -> float:
    """Motor revolutions per drum revolution: (f/p) / (f/16.1) = 16.1/p [-]."""
    return SUPPLY_HZ_PER_DRUM_HZ / pole_pairs


def load_torque_motor_nm(drum_alpha, drum_omega, c: InertialLoadConfig):
    """Load at the motor shaft: (J_d·alpha_d + b·omega_d + T_c·sign omega_d)/n + J_m·n·alpha_d [N·m].

    drum_alpha [rad/s²] and drum_omega [rad/s] are the drum's.
    """
    n = gear_ratio(c.pole_pairs)
    alpha, omega = np.asarray(drum_alpha, float), np.asarray(drum_omega, float)
    at_drum = c.drum_inertia_kgm2 * alpha + c.viscous_nm_per_rad_s * omega + c.coulomb_nm * np.sign(omega)
    return at_drum / n + c.motor_inertia_kgm2 * n * alpha


class InertialLoad:
    """A `Plant`: the drum follows the supply frequency; revolutions by the trapezoidal rule."""

    def __init__(self, config: InertialLoadConfig | None = None, t0_ns: int = 0) -> None:
        self.config = config or InertialLoadConfig()
        self.t_ns = t0_ns
        self.drum_hz = 0.0
        self.revolutions = 0.0

    def step(self, t_ns: int, supply_hz: float, relays: Relays) -> PlantState:
        dt_ns = t_ns - self.t_ns
        if dt_ns < 0:
            raise ValueError(f"time went backwards: {t_ns} < {self.t_ns}")
        drum_hz = supply_hz / SUPPLY_HZ_PER_DRUM_HZ
        dt = dt_ns / 1e9
        alpha = 2 * math.pi * (drum_hz - self.drum_hz) / dt if dt_ns else 0.0
        self.revolutions += 0.5 * (drum_hz + self.drum_hz) * dt
        self.drum_hz, self.t_ns = drum_hz, t_ns
        torque = float(load_torque_motor_nm(alpha, 2 * math.pi * drum_hz, self.config))
        amb = self.config.ambient_c
        return PlantState(t_ns, drum_hz, self.revolutions, torque, (amb, amb, amb, amb))
