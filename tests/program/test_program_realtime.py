"""`camdrum run` in real time (over a pty pair): scripted actions keep their times, and a latched
drive fault is reset before the start. Each run lasts a few seconds of wall time."""
from __future__ import annotations

import pytest

from rig.profile import Role
from job.session import Timing, Wiring
from networks.actions import parse_at

pytestmark = [pytest.mark.serial, pytest.mark.realtime]


class WriteTap:
    """Between the pty server and the slave: the registers of the writes (FC6) in the order they arrive."""

    def __init__(self, slave) -> None:
        self.slave, self.profile, self.writes = slave, slave.profile, []

    def handle_frame(self, frame: bytes, now_ns: int):
        if len(frame) >= 8 and frame[1] == 6:
            self.writes.append(int.from_bytes(frame[2:4], "big"))
        return self.slave.handle_frame(frame, now_ns)


def first_true(s, tag: str, until_s: float) -> float | None:
    while s.elapsed_s < until_s:
        s.step()
        if s.cpu.read(tag):
            return s.elapsed_s
    return None


def test_scripted_actions_keep_their_times_in_real_time(h, tags):
    """Issue 11 item 1: each action fires when its time since start-up has come, not all in the first scan."""
    acts = [parse_at(a, tags) for a in ("t=0.3s:press Init", "t=0.8s:press Program", "t=1.3s:press Start")]
    s = h.session(tags, "demo", actions=acts, wiring=Wiring.PTY, timing=Timing(cycle_ms=10.0))
    try:
        s.start()
        times = [first_true(s, tag, 3.0) for tag in ("Init_Button", "Program_Button", "Start_Button")]
    finally:
        s.close()
    for got, due in zip(times, (0.3, 0.8, 1.3)):
        assert got is not None and due - 0.011 <= got <= due + 0.25, (times, due)  # late only by load


def test_a_latched_drive_fault_is_reset_before_the_start_in_real_time(h, tags):
    """Issue 11 item 2: the drive's watchdog fault is latched; Init, Program and Start land in one scan.
    The writes go out in the program's order (mode, fault reset, speed, run), and the drive runs."""
    acts = [parse_at(a, tags) for a in ("t=0.2s:press Init", "t=0.2s:press Program", "t=0.2s:press Start")]
    s = h.session(tags, h.program((20, 50)), actions=acts, wiring=Wiring.PTY, timing=Timing(cycle_ms=10.0))
    profile = s.drive.profile
    s.drive.fault_code = profile.fault_codes.comm_loss
    tap = s.line.slave = WriteTap(s.line.slave)
    try:
        s.start()
        end = 4.0
        while s.elapsed_s < end and not s.drive.running:
            s.step()
        s.run_for(0.3)
    finally:
        s.close()
    order = [profile.base_address(profile.field(r)) for r in (Role.mode, Role.fault_reset, Role.preset_select,
                                                              Role.command)]
    assert tap.writes[:4] == order
    assert s.drive.running and s.drive.fault_code == 0
    assert not s.cpu.read("Drive_Fault") and s.cpu.read("Program_Active") and not s.observer.refusals
