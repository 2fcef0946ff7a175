"""The stand-in plant and the bench's I/O driver."""
from __future__ import annotations

import struct

import pytest
from hypothesis import given, settings, strategies as st

from drive_sim.coupling import DrivePlant
from drive_sim.drive import Drive
from drive_sim.plant_api import Relays
from rig.profile import load_profile
from drive_sim.standin import StandinPlant, ThermalParams, thermal_step
from job.plant_io import PlantIO, sm1231_raw


def test_drum_follows_the_drive_and_counts_revolutions():
    p = StandinPlant()
    for k in range(1, 1001):
        st_ = p.step(k * 10_000_000, 32.2, Relays())
    assert st_.drum_hz == pytest.approx(2.0)
    assert st_.drum_revolutions == pytest.approx(20.0, rel=1e-3)


def test_thermocouples_warm_with_running_and_cool_with_the_relays():
    p = ThermalParams()
    hot = thermal_step((22.0,) * 4, 3.75, Relays(), 3600.0, p)
    cooled = thermal_step((22.0,) * 4, 3.75, Relays(air_valve=True, motor_fan=True), 3600.0, p)
    assert all(h > 40 for h in hot[:3])
    assert all(c < h for c, h in zip(cooled, hot))
    assert thermal_step((50.0,) * 4, 0.0, Relays(), 1e6, p) == pytest.approx((22.0,) * 4)


@settings(max_examples=50, deadline=None)
@given(t0=st.floats(0, 200), f=st.floats(0, 4), dt=st.floats(0.01, 100))
def test_thermal_step_is_exact_for_constant_inputs(t0, f, dt):
    """Two half steps equal one whole step (the solution is exact, not an Euler step)."""
    p = ThermalParams()
    whole = thermal_step((t0,) * 4, f, Relays(fan_outlet=True), dt, p)
    half = thermal_step(thermal_step((t0,) * 4, f, Relays(fan_outlet=True), dt / 2, p), f, Relays(fan_outlet=True), dt / 2, p)
    assert whole == pytest.approx(half, rel=1e-9, abs=1e-9)


def test_sm1231_values():
    assert sm1231_raw(None) == 32767
    assert sm1231_raw(23.46) == 235
    assert sm1231_raw(-5.0) == -50
    assert sm1231_raw(1e6) == 32767


def test_plant_io_maps_the_process_image():
    drive = Drive(load_profile("nfo-sinus"))
    drive.set_knob(16.1, run=True)  # local mode: the knob runs the drum at 1 Hz
    plant = StandinPlant(broken={2}, override_c={0: 55.5})
    io = PlantIO(DrivePlant(drive, plant, step_ns=10_000_000))
    q = bytearray(8)
    q[0] = 0b101
    io.write_outputs(bytes(q), 0)
    assert io.relays == Relays(air_valve=True, fan_outlet=False, motor_fan=True)
    image = bytearray(1024 + 8)
    io.read_inputs(image, 20_000_000_000)
    revs = struct.unpack_from(">i", image, 1000)[0]
    assert revs == int(plant.drum.revolutions) and revs > 10
    assert struct.unpack_from(">hhhh", image, 96)[0] == 555
    assert struct.unpack_from(">hhhh", image, 96)[2] == 32767
