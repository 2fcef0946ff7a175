"""The inertial drum behind the gear stage, and the drive and plant stepped together."""
from __future__ import annotations

import math

import pytest
from hypothesis import given, settings, strategies as st

from drive_sim.coupling import DrivePlant
from drive_sim.drive import Drive
from drive_sim.inertial_load import InertialLoad, InertialLoadConfig, gear_ratio, load_torque_motor_nm
from rig.constants import SUPPLY_HZ_PER_DRUM_HZ
from drive_sim.plant_api import Plant, PlantState, Relays
from rig.profile import Role

S = 1_000_000_000


def test_inertial_load_reports_a_plant_state():
    plant: Plant = InertialLoad()
    state = plant.step(S, 16.1, Relays())
    assert isinstance(state, PlantState) and state.t_ns == S
    assert state.drum_hz == pytest.approx(1.0) and state.thermocouples_c == (22.0,) * 4


@settings(max_examples=40, deadline=None)
@given(alpha=st.floats(-20, 20), omega=st.floats(0.1, 40))
def test_load_torque_is_inertia_plus_friction_reflected(alpha, omega):
    c = InertialLoadConfig()
    n = gear_ratio(c.pole_pairs)
    expect = (c.drum_inertia_kgm2 * alpha + c.viscous_nm_per_rad_s * omega + c.coulomb_nm) / n \
        + c.motor_inertia_kgm2 * n * alpha
    assert float(load_torque_motor_nm(alpha, omega, c)) == pytest.approx(expect)
    # power balance: what the motor delivers equals what the drum takes
    p_motor = float(load_torque_motor_nm(alpha, omega, c.model_copy(update={"motor_inertia_kgm2": 0}))) * omega * n
    p_drum = (c.drum_inertia_kgm2 * alpha + c.viscous_nm_per_rad_s * omega + c.coulomb_nm) * omega
    assert p_motor == pytest.approx(p_drum)


def test_revolutions_integrate_the_ramp_exactly(nfo):
    d = Drive(nfo, watchdog_ms=0, initial_mode="bus")
    plant = InertialLoad()
    dp = DrivePlant(d, plant)
    d.write_registers(6, nfo.base_address(nfo.field(Role.setpoint_hz)), [322])   # 32.2 Hz
    d.write_registers(6, nfo.base_address(nfo.field(Role.command)), [0x101])
    state = dp.advance_to(10 * S)
    # 5 s per 50 Hz: 3.22 s of ramp to 32.2 Hz, then constant; drum = supply / 16.1
    t_ramp = 32.2 / 10.0
    revs = (0.5 * 32.2 * t_ramp + 32.2 * (10 - t_ramp)) / SUPPLY_HZ_PER_DRUM_HZ
    assert state.drum_hz == pytest.approx(2.0)
    assert state.drum_revolutions == pytest.approx(revs, rel=1e-3)
    # at constant speed only friction is left
    c = plant.config
    friction = (c.viscous_nm_per_rad_s * 2 * math.pi * 2.0 + c.coulomb_nm) / gear_ratio(c.pole_pairs)
    assert state.load_torque_motor_nm == pytest.approx(friction)
    assert d.load_torque_nm == pytest.approx(friction)


def test_accelerating_drum_loads_the_motor(nfo):
    d = Drive(nfo, watchdog_ms=0, initial_mode="bus")
    dp = DrivePlant(d, InertialLoad())
    d.write_registers(6, nfo.base_address(nfo.field(Role.setpoint_hz)), [400])
    d.write_registers(6, nfo.base_address(nfo.field(Role.command)), [0x101])
    accel = dp.advance_to(2 * S)
    steady = dp.advance_to(10 * S)
    assert accel.load_torque_motor_nm > steady.load_torque_motor_nm > 0


def test_advance_to_steps_at_the_fixed_step_and_refuses_the_past(nfo):
    calls = []

    class Recorder:
        def step(self, t_ns, supply_hz, relays):
            calls.append(t_ns)
            return InertialLoad.step(plant, t_ns, supply_hz, relays)

    plant = InertialLoad()
    dp = DrivePlant(Drive(nfo), Recorder(), step_ns=1_000_000)
    dp.advance_to(3_500_000)
    assert calls == [0, 1_000_000, 2_000_000, 3_000_000, 3_500_000]
    with pytest.raises(ValueError, match="backwards"):
        dp.advance_to(1_000_000)
