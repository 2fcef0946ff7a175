"""The stand-in plant: the drum as an inertial load, and four warming thermocouples.

Enough plant for the program to run against until the suspension model
(`drive_sim.plant`) takes its place behind the same `Plant` interface:

- the drum and its load torque come from the drive emulator's `InertialLoad`
  (drum Hz = supply Hz / 16.1, slip ignored; revolutions by the trapezoidal rule),
  so the HSC counts whole revolutions of it;
- each thermocouple warms with the work the drum does and cools towards
  ambient, faster when the relays run the air stream, the fan or the motor fan.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from drive_sim.inertial_load import InertialLoad, InertialLoadConfig
from drive_sim.plant_api import PlantState, Relays


@dataclass(frozen=True)
class ThermalParams:
    """Thermal constants of the stand-in (chosen to look like a bench, not measured)."""

    ambient_c: float = 22.0
    heating_c_per_s_per_hz: tuple[float, float, float, float] = (0.020, 0.016, 0.012, 0.010)
    """Warming rate of each channel per drum Hz [°C/s/Hz] (damper, spring, tire, motor casing)."""
    cooling_per_s: float = 1 / 600
    """Natural cooling rate constant [1/s]."""
    air_per_s: float = 1 / 300
    """Extra cooling rate with the 24 VDC air stream [1/s] (channels 1-3)."""
    fan_per_s: float = 1 / 200
    """Extra cooling rate with the 230 VAC fan [1/s] (channels 1-3)."""
    motor_fan_per_s: float = 1 / 150
    """Extra cooling rate of the motor-casing channel (4) with the motor fan [1/s]."""


def thermal_step(temps_c: tuple[float, ...], drum_hz: float, relays: Relays, dt_s: float,
                 p: ThermalParams) -> tuple[float, ...]:
    """Exact step of dT/dt = h·|f_drum| − g·(T − T_amb) over `dt_s` [s] with constant inputs.

    T [°C] per channel; h [°C/s/Hz] the heating rate, g [1/s] the cooling rate
    (natural + the relays that reach that channel). Exact for piecewise-constant
    inputs: T(t+dt) = T_eq + (T − T_eq)·exp(−g·dt), T_eq = T_amb + h·|f|/g.
    Plain floats: it runs once per coupling step.
    """
    out = []
    object_g = p.cooling_per_s + p.air_per_s * relays.air_valve + p.fan_per_s * relays.fan_outlet
    motor_g = p.cooling_per_s + p.motor_fan_per_s * relays.motor_fan
    for i, (t, h) in enumerate(zip(temps_c, p.heating_c_per_s_per_hz)):
        g = object_g if i < 3 else motor_g
        t_eq = p.ambient_c + h * abs(drum_hz) / g
        out.append(t_eq + (t - t_eq) * math.exp(-g * dt_s))
    return tuple(out)


@dataclass
class StandinPlant:
    """A `Plant`: the inertial drum plus four thermocouples.

    `broken` lists channels (0-3) whose wire is broken (read as None);
    `override_c` pins a channel's reading (tests drive temperatures with it).
    """

    mechanics: InertialLoadConfig = field(default_factory=InertialLoadConfig)
    thermal: ThermalParams = field(default_factory=ThermalParams)
    broken: set[int] = field(default_factory=set)
    override_c: dict[int, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.drum = InertialLoad(self.mechanics)
        self.temps_c = (self.thermal.ambient_c,) * 4

    def step(self, t_ns: int, supply_hz: float, relays: Relays) -> PlantState:
        dt_s = (t_ns - self.drum.t_ns) / 1e9
        before_hz = self.drum.drum_hz
        state = self.drum.step(t_ns, supply_hz, relays)
        self.temps_c = thermal_step(self.temps_c, 0.5 * (before_hz + state.drum_hz), relays, dt_s, self.thermal)
        readings = tuple(None if i in self.broken else float(self.override_c.get(i, self.temps_c[i]))
                         for i in range(4))
        return PlantState(state.t_ns, state.drum_hz, state.drum_revolutions, state.load_torque_motor_nm, readings)
