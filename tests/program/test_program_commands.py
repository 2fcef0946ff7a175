"""Network 16's commands as the technician uses them, and the comm-loss path end to end."""
from __future__ import annotations

import pytest

from rig.profile import Role


def test_initiering_puts_the_drive_in_bus_standby(h, tags):
    s = h.session(tags, "demo")
    s.start()
    s.run_for(0.5)
    assert not s.drive.in_bus_mode and not s.cpu.read("Drive_Bus_Standby")
    h.press(s, "Init_Button")
    s.run_for(0.5)
    assert s.drive.in_bus_mode and s.cpu.read("Drive_Bus_Standby")


def test_start_before_initiering_is_refused_by_the_drive_and_nothing_stays_running(h, tags):
    s = h.session(tags, "demo")
    s.start()
    h.press(s, "Program_Button")
    h.press(s, "Start_Button")
    s.run_for(1.0)
    assert not s.drive.running
    assert s.cpu.read("Start_Refused") and not s.cpu.read("Program_Active")


def test_velocity_screen_writes_a_new_preset(h, tags):
    s = h.session(tags, "demo")
    h.start_program(s)
    s.cpu.queue_write("Preset2_Hz_New", 24.15)
    h.press(s, "Preset2_Write")
    s.run_for(0.5)
    field = s.drive.profile.field(Role.preset_2)
    typed = s.cpu.read("Preset2_Hz_New")  # a Real: 24.15 as float32
    assert s.drive.presets_hz[1] == pytest.approx(round(typed * field.scale) / field.scale)
    assert s.cpu.read("Preset2_Hz") == pytest.approx(s.drive.presets_hz[1])
    assert s.cpu.read("Preset2_kmh") == pytest.approx(s.drive.presets_hz[1] / 16.1 * 12, abs=1e-4)


def test_manual_hands_the_drive_back_to_its_knob(h, tags):
    s = h.session(tags, "demo")
    h.start_program(s)
    s.run_for(1)
    h.press(s, "Manual_Button")
    s.run_for(0.5)
    assert s.drive.mode == s.drive.profile.modes.local
    assert s.cpu.read("Manual_Mode") and not s.cpu.read("Program_Active")
    s.drive.set_knob(20.0, run=True)
    s.run_for(8)
    assert s.cpu.read("Drive_Output_Hz") == pytest.approx(20.0)  # the PLC still monitors


def test_comm_loss_alarm_watchdog_and_recovery(h, tags):
    s = h.session(tags, h.program((35, 500)))
    h.start_program(s)
    s.run_for(2)
    assert s.drive.running
    s.port.link.offline = True
    s.run_for(1.2)
    assert not s.drive.running  # the drive's watchdog: no request for 1 s
    s.run_for(2.5)
    cpu = s.cpu
    assert cpu.read("Comm_Fault") and not cpu.read("Program_Active")
    assert s.observer.stops[-1]["reason"] == "comm loss"
    s.port.link.offline = False
    s.run_for(2)
    assert not cpu.read("Comm_Fault")
    assert s.drive.fault_code == s.drive.profile.fault_codes.comm_loss
    assert not cpu.read("Drive_Fault")
    h.press(s, "Start_Button")  # before initialising: the faulted drive refuses the run (exception 04)
    s.run_for(1)
    assert cpu.read("Drive_Fault") and cpu.read("Start_Refused") and not s.drive.running
    h.press(s, "Init_Button")
    s.run_for(0.5)
    assert s.drive.fault_code == 0 and not cpu.read("Drive_Fault")
    h.press(s, "Start_Button")
    s.run_for(1)
    assert s.drive.running and cpu.read("Program_Active")
