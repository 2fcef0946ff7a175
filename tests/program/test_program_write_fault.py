"""A speed write that fails while the drive runs: the program must stop the drive, not just drop its bit.

The drive is the emulated NFO Sinus behind the in-process link; a tap in front of it
refuses (exception 03) or never answers (no reply to any attempt) the first preset select
of step 2, the write the cyclic program sends at the step change. Before the fix, network 5
took it for a refused start: the active bit dropped, no stop went out, and the drive ran
on at step 1's speed.
"""
from __future__ import annotations

from types import SimpleNamespace

import pytest

from rig.profile import Role
from plc.rtu_line import with_crc
from job.session import DriveOptions, Timing
from networks.actions import parse_at

STOP_REASON_WRITE_FAILED = 6
SMODE_STOP, SMODE_RUN = 0, 0x101
"""NFO Sinus SMODE values (SPEC, drive register map)."""


def tapped_session(h, tags, failing: str, refuse_stops: int = 0):
    """Step 1 at 45 km/h (preset 7) for 3 rotations, then 25 km/h (preset 4): its select write fails.

    The drive's watchdog is off, as on a drive whose comm-loss trip is not set up, so only the
    program can stop it."""
    s = h.session(tags, h.program((45, 3), (25, 50)), drive=DriveOptions(watchdog_ms=0), actions=[
        parse_at(a, tags) for a in ("t=0.1s:press Init", "t=0.4s:press Program", "t=0.7s:press Start")])
    profile = s.drive.profile
    select = profile.base_address(profile.field(Role.preset_select))
    command = profile.base_address(profile.field(Role.command))
    handle = s.port.link._handle
    s.wire = []  # (t_s, register, value) of every single-register write that reached the tap
    left = {"select": 3 if failing == "drop" else 1, "stops": refuse_stops}  # drop: every attempt (RETRIES 2)

    def tap(frame, now_ns):
        if frame[1] == 6:
            reg, value = int.from_bytes(frame[2:4], "big"), int.from_bytes(frame[4:6], "big")
            s.wire.append((now_ns / 1e9, reg, value))
            refused = reg == select and value == 4 and left["select"] > 0
            left["select"] -= refused
            if reg == command and value == SMODE_STOP and left["stops"] and s.drive.running:
                left["stops"] -= 1
                refused = True
            if refused:
                if failing == "drop":
                    return None
                return SimpleNamespace(frame=with_crc(bytes([frame[0], 0x86, 0x03])), delay_ns=1_000_000)
        return handle(frame, now_ns)

    s.port.link._handle = tap
    s.select, s.command = select, command
    return s


def run_until_failed(s, limit_s: float = 30.0):
    """Scan until the step-2 select has failed (the tap saw it and no transaction is open); its time."""
    s.start()
    end = s.cpu.now_ns + round(limit_s * 1e9)
    while s.cpu.now_ns < end:
        s.step()
        tried = [t for t, reg, value in s.wire if reg == s.select and value == 4]
        if tried and not s.cpu.read("Write_Request") and not s.port.link.busy:
            return tried[0]
    raise AssertionError(f"the step-2 select never failed within {limit_s} s; writes {s.wire}")


@pytest.mark.parametrize("failing", ["refuse", "drop"])
def test_a_failed_speed_write_mid_run_stops_the_drive_and_shows_the_fault(h, tags, failing):
    s = tapped_session(h, tags, failing)
    try:
        failed_at = run_until_failed(s)
        assert s.drive.running, "the drive ran at step 1's speed when the step-2 write failed"
        s.run_for(0.5)
        stops = [t for t, reg, value in s.wire if reg == s.command and value == SMODE_STOP and t > failed_at]
        assert stops, f"no stop went out after the failed write; writes {s.wire}"
        # The stop bound of the interlocks (4 scans + 2 transactions + 1 cycle at 20 ms: 150 ms) from the failure,
        # which comes 3 x RESP_TO (1 s) after the request for a drive that never answers.
        assert stops[0] - failed_at <= (3.0 if failing == "drop" else 0) + 0.15
        s.run_for(20)
        assert not s.drive.running and s.drive.output_hz == 0
        assert s.cpu.read("Stop_Write_Fault") and s.cpu.read("Stop_Request")
        assert s.cpu.read("Stop_Reason") == STOP_REASON_WRITE_FAILED
        assert not s.cpu.read("Program_Active") and not s.cpu.read("Motor_Fan")
        assert not s.cpu.read("Start_Refused") and not s.observer.refusals  # not a refused start
        assert [st["reason"] for st in s.observer.stops] == ["write failed"]
        assert not [w for w in s.wire if w[0] > failed_at and w[1] == s.command and w[2] == SMODE_RUN]

        h.press(s, "Start_Button")  # the technician restarts: the fault clears, the drive runs again
        s.run_for(1.0)
        assert not s.cpu.read("Stop_Write_Fault") and s.cpu.read("Program_Active") and s.drive.running
    finally:
        s.close()


def test_a_refused_stop_after_the_write_fault_is_asked_again(h, tags):
    s = tapped_session(h, tags, "refuse", refuse_stops=1)
    try:
        failed_at = run_until_failed(s)
        s.run_for(2.0)
        stops = [t for t, reg, value in s.wire if reg == s.command and value == SMODE_STOP and t > failed_at]
        assert len(stops) == 2 and not s.drive.running, s.wire
    finally:
        s.close()


def test_a_start_the_drive_refuses_is_still_a_refused_start_without_a_stop(h, tags):
    """Not running yet (no run acknowledged): a refused step-1 select stays a refused start, and no stop
    is sent (a drive outside bus mode would refuse it for ever, and the stop would hold back Initiering)."""
    s = h.session(tags, h.program((45, 3)), actions=[
        parse_at(a, tags) for a in ("t=0.1s:press Init", "t=0.4s:press Program", "t=0.7s:press Start")])
    profile = s.drive.profile
    select = profile.base_address(profile.field(Role.preset_select))
    command = profile.base_address(profile.field(Role.command))
    handle, wire = s.port.link._handle, []

    def tap(frame, now_ns):
        if frame[1] == 6:
            wire.append(int.from_bytes(frame[2:4], "big"))
            if wire[-1] == select:
                return SimpleNamespace(frame=with_crc(bytes([frame[0], 0x86, 0x03])), delay_ns=1_000_000)
        return handle(frame, now_ns)

    s.port.link._handle = tap
    try:
        s.start()
        s.run_for(2.0)
        assert s.cpu.read("Start_Refused") and not s.cpu.read("Stop_Write_Fault")
        assert command not in wire and not s.drive.running
        assert len(s.observer.refusals) == 1 and not s.observer.stops
    finally:
        s.close()


@pytest.mark.parametrize("stop_after_ms", [0, 40, 80, 140])
def test_a_stop_pressed_during_the_start_is_not_followed_by_the_run(h, tags, stop_after_ms):
    """The start's speed and run go out one after the other; a stop between them cancels the run.
    Before, the run waited behind the stop and went out after it: the drive ran, the program showed it stopped."""
    press_stop = 0.7 + stop_after_ms / 1000
    s = h.session(tags, h.program((45, 30)), timing=Timing(cycle_ms=10.0), actions=[
        parse_at(a, tags) for a in ("t=0.1s:press Init", "t=0.4s:press Program", "t=0.7s:press Start",
                                    f"t={press_stop:g}s:press Stop")])
    command = s.drive.profile.base_address(s.drive.profile.field(Role.command))
    handle, wire = s.port.link._handle, []

    def tap(frame, now_ns):
        if frame[1] == 6 and int.from_bytes(frame[2:4], "big") == command:
            wire.append(int.from_bytes(frame[4:6], "big"))
        return handle(frame, now_ns)

    s.port.link._handle = tap
    try:
        s.start()
        s.run_for(3.0)
        assert SMODE_STOP in wire, wire
        assert SMODE_RUN not in wire[wire.index(SMODE_STOP):], wire
        assert not s.drive.running and not s.cpu.read("Program_Active")
    finally:
        s.close()
