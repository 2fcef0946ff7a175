"""The in-process RTU link: real frames to drive_sim's slave, wire time charged in virtual time."""
from __future__ import annotations

import pytest

from drive_sim.drive import Drive
from drive_sim.profile import Role, load_profile
from drive_sim.slave import RtuSlave
from plc.modbus_link import InProcessLink, LineSettings, Request


@pytest.mark.parametrize("request_len,reply_len,per_s", [(8, 7, 43.6), (8, 25, 24.0), (8, 8, 41.7)])
def test_wire_limit_at_9600_8n1(request_len, reply_len, per_s):
    """SPEC §4: 10-bit characters, two t3.5 gaps per transaction, zero turnaround."""
    assert 1e9 / LineSettings(9600).transaction_ns(request_len, reply_len) == pytest.approx(per_s, abs=0.05)


def test_character_format():
    assert LineSettings(9600, parity=0).char_bits == 10
    assert LineSettings(9600, parity=2).char_bits == 11
    assert LineSettings(9600, stop_bits=2).char_bits == 11
    assert LineSettings(38400).t35_ns == 1_750_000
    assert LineSettings(9600).t35_ns == 3_645_833


def drive_link(**kw):
    profile = load_profile("nfo-sinus")
    drive = Drive(profile)
    slave = RtuSlave(drive, 1, turnaround_ns=kw.pop("turnaround_ns", 0))
    return profile, drive, InProcessLink(slave.handle_frame, LineSettings(), **kw)


def poll_until(link, start_ns, step_ns=100_000):
    t = start_ns
    while (r := link.poll(t)) is None:
        t += step_ns
    return r, t


def test_a_read_completes_exactly_after_its_wire_time():
    profile, drive, link = drive_link(turnaround_ns=2_000_000)
    f = profile.field(Role.mode)
    req = Request(1, 3, profile.base_address(f), 1)
    link.submit(req, 0)
    expected = LineSettings().transaction_ns(8, 7, turnaround_ns=2_000_000)
    assert link.poll(expected - 1) is None
    result = link.poll(expected)
    assert result["status"] == 0 and result["values"] == [profile.modes.local]


def test_writes_reach_the_drive_and_refusals_come_back_as_status():
    profile, drive, link = drive_link()
    mode = profile.field(Role.mode)
    link.submit(Request(1, 6, profile.base_address(mode), 1, (profile.modes.bus,)), 0)
    result, t = poll_until(link, 0)
    assert result["status"] == 0 and drive.in_bus_mode
    link.submit(Request(1, 3, profile.base_address(mode) + 1, 1), t)  # not an ADI's base register
    result, _ = poll_until(link, t)
    assert result["status"] == 0x8383  # exception 02


def test_virtual_run_is_deterministic():
    def run():
        profile, drive, link = drive_link()
        out, t = [], 0
        for a in (0, 1, 2, 0):
            link.submit(Request(1, 3, profile.base_address(profile.field(Role.output_hz)) + a, 1), t)
            r, t = poll_until(link, t, 333_333)
            out.append((r["status"], t))
        return out

    assert run() == run()
