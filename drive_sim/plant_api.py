"""The one interface between the emulated drive and whatever turns behind it.

The drive's output frequency goes in; the drum's motion, the load it puts on
the motor, and the thermocouple readings come out. The stand-in plant of the
program, the inertial load of the drive emulator and the suspension-on-drum
model all implement `Plant`, so any of them can sit behind the drive unchanged.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

@dataclass(frozen=True)
class Relays:
    """The PLC's cooling outputs (network 29) as the plant sees them."""

    air_valve: bool = False
    fan_outlet: bool = False
    motor_fan: bool = False


@dataclass(frozen=True)
class PlantState:
    """What the plant reports after advancing to `t_ns`."""

    t_ns: int
    drum_hz: float
    """Drum rotational frequency [Hz]."""
    drum_revolutions: float
    """Revolutions since the plant started [-]; the HSC counts its whole-number crossings."""
    load_torque_motor_nm: float
    """Load torque at the motor shaft [N·m], reflected through the gear stage (inertia and road forces included)."""
    thermocouples_c: tuple[float | None, float | None, float | None, float | None]
    """Four type K readings [°C]; None is a broken wire."""


class Plant(Protocol):
    def step(self, t_ns: int, supply_hz: float, relays: Relays) -> PlantState:
        """Advance from the previous call's time to `t_ns` [ns, integer] with the drive at `supply_hz` [Hz]."""
        ...
