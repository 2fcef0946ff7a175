"""The drive model: modes, run/stop, ramps, presets, resolution, motor quantities, watchdog, faults."""
from __future__ import annotations

import pytest
from hypothesis import given, settings, strategies as st

from drive_sim import motor
from drive_sim.drive import Drive, ModbusError
from rig.profile import Role

S = 1_000_000_000


def write(drive, profile, role, value):
    f = profile.field(Role(role))
    drive.write_registers(16 if f.words > 1 else 6, profile.base_address(f), f.encode(value))


def read(drive, profile, role):
    f = profile.field(Role(role))
    return f.decode(drive.read_registers(3, profile.base_address(f), f.words))


def run_for(drive, t_end, torque=0.0, step=10_000_000):
    t = drive.t_ns
    while t < t_end:
        t = min(t + step, t_end)
        drive.note_request(t)  # a master polling keeps the watchdog quiet
        drive.advance(t, torque)


def test_powers_up_local_and_refuses_bus_writes_with_the_documented_code(nfo):
    d = Drive(nfo)
    assert not d.in_bus_mode
    for role, value in [("setpoint_hz", 30.0), ("command", 0x101), ("preset_3", 20.0)]:
        with pytest.raises(ModbusError) as info:
            write(d, nfo, role, value)
        assert info.value.code == nfo.exceptions.not_in_bus_mode == 1
    # initialisation: MODE = bus -> bus standby (bus mode, stopped)
    write(d, nfo, "mode", 3)
    assert d.in_bus_mode and not d.running and read(d, nfo, "command") == 0
    write(d, nfo, "setpoint_hz", 30.0)
    assert d.setpoint_hz == 30.0


def test_local_mode_follows_the_knob_only(nfo):
    d = Drive(nfo, watchdog_ms=0)
    d.set_knob(20.0, run=True)
    run_for(d, 10 * S)
    assert d.output_hz == pytest.approx(20.0)
    write(d, nfo, "mode", 3)          # switching to bus drops the knob's run: bus standby
    run_for(d, 20 * S)
    assert d.output_hz == 0.0


def test_run_ramps_at_the_configured_rate_and_stop_ramps_down(nfo, bus_drive):
    d = bus_drive
    write(d, nfo, "accel_s", 10.0)    # 10 s per 50 Hz up
    write(d, nfo, "decel_s", 2.0)     # 2 s per 50 Hz down
    write(d, nfo, "setpoint_hz", 40.0)
    write(d, nfo, "command", 0x101)
    run_for(d, 4 * S)
    assert d.output_hz == pytest.approx(20.0, abs=0.01)
    assert read(d, nfo, "control_hz") == 40.0
    run_for(d, 9 * S)
    assert d.output_hz == pytest.approx(40.0)
    write(d, nfo, "command", 0)
    run_for(d, 10 * S)
    assert d.output_hz == pytest.approx(15.0, abs=0.01)   # 1 s at 25 Hz/s
    run_for(d, 12 * S)
    assert d.output_hz == 0.0 and read(d, nfo, "command") == 0


def test_presets_select_the_target_and_are_writable(nfo, bus_drive):
    d = bus_drive
    assert [read(d, nfo, f"preset_{n}") for n in range(1, 8)] == [16.1, 24.15, 26.83, 33.54, 46.96, 53.67, 60.38]
    write(d, nfo, "preset_2", 25.0)
    write(d, nfo, "preset_select", 2)
    write(d, nfo, "command", 0x101)
    run_for(d, 10 * S)
    assert d.output_hz == pytest.approx(25.0)
    write(d, nfo, "preset_select", 0)
    write(d, nfo, "setpoint_hz", 12.3)
    run_for(d, 20 * S)
    assert d.output_hz == pytest.approx(12.3)


def test_setpoint_resolution_is_the_profiles(nfo, bus_drive):
    f = nfo.field(Role.setpoint_hz)
    bus_drive.write_registers(6, nfo.base_address(f), [301])
    assert bus_drive.setpoint_hz == pytest.approx(30.1)
    with pytest.raises(ModbusError) as info:
        bus_drive.write_registers(6, nfo.base_address(f), [801])
    assert info.value.code == 3


@settings(max_examples=40, deadline=None)
@given(torque=st.floats(-40, 60), hz=st.floats(5, 70))
def test_current_power_and_power_factor_follow_the_load(nfo, torque, hz):
    d = Drive(nfo, watchdog_ms=0, initial_mode="bus")
    write(d, nfo, "setpoint_hz", round(hz, 1))
    write(d, nfo, "command", 0x101)
    run_for(d, 30 * S, torque=torque)
    m = d.motor
    omega = 2 * 3.141592653589793 * d.output_hz / m.pole_pairs
    p_expect = torque * omega / m.efficiency if torque >= 0 else torque * omega * m.efficiency
    assert d.value(Role.power_w) == pytest.approx(p_expect, rel=1e-9, abs=1e-9)
    assert read(d, nfo, "power_w") == pytest.approx(p_expect, abs=0.5)
    assert d.value(Role.current_a) >= float(motor.current_a(0.0, d.output_hz, m)) - 1e-12
    pf = d.value(Role.power_factor)
    assert -1 <= pf <= 1
    if abs(torque) > 1e-6:  # a subnormal torque rounds to a zero power factor
        assert (pf > 0) == (torque > 0)


def test_rated_torque_at_rated_frequency_draws_rated_current(nfo):
    m = Drive(nfo).motor
    assert float(motor.current_a(m.torque_nm, 50.0, m)) == pytest.approx(m.current_a)
    assert float(motor.current_a(0.0, 0.0, m)) == 0.0
    assert float(motor.rotor_rpm(m.torque_nm, 50.0, m)) == pytest.approx(1440.0)


def test_watchdog_stops_on_comm_loss_and_needs_a_reset(nfo):
    d = Drive(nfo, watchdog_ms=500, initial_mode="bus")
    write(d, nfo, "setpoint_hz", 30.0)
    write(d, nfo, "command", 0x101)
    run_for(d, 8 * S)                      # polled: running at 30 Hz
    assert d.output_hz == pytest.approx(30.0) and d.fault_code == 0
    d.advance(8 * S + 400_000_000, 0.0)    # 0.4 s of silence: still fine
    assert d.running
    d.advance(8 * S + 600_000_000, 0.0)    # 0.6 s: trip
    assert not d.running and d.fault_code == nfo.fault_codes.comm_loss
    assert read(d, nfo, "fault_code") == nfo.fault_codes.comm_loss
    d.advance(9 * S, 0.0)
    assert 0 < d.output_hz < 30.0          # a controlled stop on the ramp, not a coast
    with pytest.raises(ModbusError) as info:
        write(d, nfo, "command", 0x101)
    assert info.value.code == nfo.exceptions.faulted
    write(d, nfo, "fault_reset", 1)
    assert d.fault_code == 0
    write(d, nfo, "command", 0x101)
    assert d.running


def test_watchdog_quiet_when_stopped_disabled_or_local(nfo):
    for kwargs in ({"watchdog_ms": 500, "initial_mode": "bus"}, {"watchdog_ms": 0, "initial_mode": "bus"}):
        d = Drive(nfo, **kwargs)
        if kwargs["watchdog_ms"] == 0:
            write(d, nfo, "command", 0x101)
        d.advance(60 * S, 0.0)
        assert d.fault_code == 0
    d = Drive(nfo, watchdog_ms=500)
    d.set_knob(10.0, True)
    d.advance(60 * S, 0.0)
    assert d.fault_code == 0 and d.output_hz == 10.0


def test_run_from_terminal_uses_the_knob_in_bus_mode(nfo, bus_drive):
    bus_drive.set_knob(18.0, run=False)
    write(bus_drive, nfo, "command", 0x081)
    run_for(bus_drive, 10 * S)
    assert bus_drive.output_hz == pytest.approx(18.0) and read(bus_drive, nfo, "command") == 0x081


def test_invalid_mode_and_command_values_get_exception_03(nfo, bus_drive):
    for role, v in [("mode", 7), ("command", 0x55)]:
        with pytest.raises(ModbusError) as info:
            write(bus_drive, nfo, role, v)
        assert info.value.code == 3


def test_abb_style_control_word_status_word_and_reset(abb):
    d = Drive(abb, watchdog_ms=300, initial_mode="local")
    with pytest.raises(ModbusError):
        write(d, abb, "command", 0x0009)
    write(d, abb, "mode", 1)
    write(d, abb, "setpoint_hz", 40.0)
    write(d, abb, "command", 0x0009)
    run_for(d, 10 * S)
    status = int(read(d, abb, "status_word"))
    b = abb.status_bits
    assert status >> b.running & 1 and status >> b.remote & 1 and status >> b.at_setpoint & 1
    assert not status >> b.fault & 1
    assert read(d, abb, "output_hz") == pytest.approx(40.0, abs=1 / 204.8)
    d.advance(11 * S, 0.0)                 # silence -> comm loss
    assert d.fault_code == abb.fault_codes.comm_loss
    assert int(read(d, abb, "status_word")) >> b.fault & 1
    with pytest.raises(ModbusError):
        write(d, abb, "command", 0x0009)
    write(d, abb, "command", 0x0089)   # rising edge of bit 7 resets, run bits restart
    assert d.fault_code == 0 and d.running
