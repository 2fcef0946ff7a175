"""A simple induction motor on a V/f drive: torque in, current, power and power factor out.

Steady state only (the drive's own time constants are far below the 1 ms step of
the coupling). Below base frequency the flux is constant, so the active current
is proportional to torque and the magnetising current is constant; above it the
voltage stays at rated and the flux (and magnetising current) falls as f_r/f.
"""
from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field


class MotorRating(BaseModel):
    """Nameplate of the drum motor (inferred: a 4-pole 5.5 kW motor suits the bench)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    power_w: float = Field(default=5500.0, gt=0)
    voltage_v: float = Field(default=400.0, gt=0)
    current_a: float = Field(default=11.0, gt=0)
    frequency_hz: float = Field(default=50.0, gt=0)
    pole_pairs: int = Field(default=2, ge=1)
    efficiency: float = Field(default=0.88, gt=0, le=1)
    power_factor: float = Field(default=0.83, gt=0, lt=1)
    slip: float = Field(default=0.04, gt=0, lt=1)
    """Rated slip [-]."""

    @property
    def torque_nm(self) -> float:
        """Rated torque [N·m] = P / omega_rated."""
        return self.power_w / (2 * math.pi * self.frequency_hz / self.pole_pairs * (1 - self.slip))


def shaft_omega(supply_hz, pole_pairs: int):
    """Synchronous shaft speed omega = 2·pi·f / p [rad/s]."""
    return 2 * np.pi * np.asarray(supply_hz, dtype=float) / pole_pairs


def current_a(torque_nm, supply_hz, m: MotorRating):
    """Stator rms current I = sqrt(I_active² + I_mag²) [A].

    I_active = I_r·pf_r·T/T_r (constant flux); I_mag = I_r·sqrt(1 − pf_r²), times
    f_r/f in field weakening; zero when the drive is not modulating (f = 0).
    """
    f = np.abs(np.asarray(supply_hz, dtype=float))
    weakening = np.maximum(f / m.frequency_hz, 1.0)  # flux falls as f_r/f above base
    i_active = m.current_a * m.power_factor * np.asarray(torque_nm, dtype=float) / m.torque_nm * weakening
    i_mag = m.current_a * math.sqrt(1 - m.power_factor**2) / weakening
    return np.where(f > 0, np.hypot(i_active, i_mag), 0.0)


def electrical_power_w(torque_nm, supply_hz, m: MotorRating):
    """Electrical power P = T·omega/eta when motoring, T·omega·eta when braking [W]."""
    p_mech = np.asarray(torque_nm, dtype=float) * shaft_omega(supply_hz, m.pole_pairs)
    return np.where(p_mech >= 0, p_mech / m.efficiency, p_mech * m.efficiency)


def power_factor(torque_nm, supply_hz, m: MotorRating):
    """cos phi = P / (sqrt(3)·U·I), U = U_r·min(f/f_r, 1) (V/f law) [-]."""
    f = np.abs(np.asarray(supply_hz, dtype=float))
    u = m.voltage_v * np.minimum(f / m.frequency_hz, 1.0)
    s = np.sqrt(3) * u * current_a(torque_nm, supply_hz, m)
    p = electrical_power_w(torque_nm, supply_hz, m)
    return np.where(s > 0, np.clip(p / np.where(s > 0, s, 1.0), -1.0, 1.0), 0.0)


def rotor_rpm(torque_nm, supply_hz, m: MotorRating):
    """Rotor speed n = 60·(f − f_slip)/p, slip frequency f_slip = s_r·f_r·T/T_r [rpm]."""
    f_slip = m.slip * m.frequency_hz * np.asarray(torque_nm, dtype=float) / m.torque_nm
    f = np.asarray(supply_hz, dtype=float)
    return np.where(f != 0, 60 * (f - np.sign(f) * f_slip) / m.pole_pairs, 0.0)
