"""The links under Modbus_Master: RTU frames to drive_sim's slave, RESP_TO and RETRIES as on the CPU.

The in-process link runs on virtual time; the serial link on a pty pair in real time.
Both must come to the same ends for the same faults. STATUS words are the manual's
literal values (SPEC §3).
"""
from __future__ import annotations

import threading

import pytest

from drive_sim.drive import Drive
from drive_sim.faults import FaultConfig, Faults
from rig.profile import Role, load_profile
from drive_sim.slave import RtuSlave
from plc.modbus_link import InProcessLink, Request, SerialLink
from plc.rtu_line import LineFormat

NO_RESPONSE, CRC_ERROR, EXC_02, WRONG_SLAVE = 0x80C8, 0x8380, 0x8383, 0x8387
CHAR = LineFormat().char_ns
T35 = LineFormat().t35_ns


@pytest.mark.parametrize("request_len,reply_len,per_s", [(8, 7, 43.6), (8, 25, 24.0), (8, 8, 41.7)])
def test_wire_limit_at_9600_8n1(request_len, reply_len, per_s):
    """SPEC §4: 10-bit characters, two t3.5 gaps per transaction, zero turnaround."""
    assert 1e9 / LineFormat(9600).transaction_ns(request_len, reply_len) == pytest.approx(per_s, abs=0.05)


def test_character_format():
    assert LineFormat(9600, parity="N").char_bits == 10
    assert LineFormat(9600, parity="E").char_bits == 11
    assert LineFormat(9600, stop_bits=2).char_bits == 11
    assert LineFormat(38400).t35_ns == 1_750_000
    assert LineFormat(9600).t35_ns == 3_645_833


def slave_link(faults: Faults | None = None, **kw) -> tuple[RtuSlave, InProcessLink]:
    slave = RtuSlave(Drive(load_profile("nfo-sinus")), 1, faults, turnaround_ns=kw.pop("turnaround_ns", 0))
    return slave, InProcessLink(slave.handle_frame, LineFormat(), **kw)


def drive_link(**kw):
    slave, link = slave_link(**kw)
    return slave.profile, slave.drive, link


def poll_until(link, start_ns, step_ns=100_000):
    t = start_ns
    while (r := link.poll(t)) is None:
        t += step_ns
    return r, t


def test_wire_time_takes_the_longer_of_t35_and_the_turnaround():
    line = LineFormat()
    assert line.transaction_ns(8, 7, turnaround_ns=2_000_000) == 15 * CHAR + 2 * T35
    assert line.transaction_ns(8, 7, turnaround_ns=5_000_000) == 15 * CHAR + 5_000_000 + T35


@pytest.mark.parametrize("turnaround_ns", [2_000_000, 5_000_000])
def test_a_read_completes_exactly_after_its_wire_time(turnaround_ns):
    profile, drive, link = drive_link(turnaround_ns=turnaround_ns)
    f = profile.field(Role.mode)
    req = Request(1, 3, profile.base_address(f), 1)
    link.submit(req, 0)
    expected = LineFormat().transaction_ns(8, 7, turnaround_ns=turnaround_ns)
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


def ended_at(polled_ns: int, expected_ns: int, step_ns: int = 100_000) -> bool:
    """`poll_until` found the result at the first poll on its grid at or after `expected_ns`."""
    return expected_ns <= polled_ns < expected_ns + step_ns


def read_output_hz(profile) -> Request:
    return Request(1, 3, profile.base_address(profile.field(Role.output_hz)), 1)


def test_each_silent_attempt_costs_a_full_resp_to_and_reaches_the_slave_once():
    """Issue 11, item 7: three no_reply faults used to end OK after 40 ms, the slave seeing the frame 4 times."""
    faults = Faults()
    slave, link = slave_link(faults, retries=2, resp_timeout_ms=1000)
    profile = slave.profile
    faults.inject("no_reply", 2)
    link.submit(read_output_hz(profile), 0)
    result, t = poll_until(link, 0)
    assert result == {"status": 0, "values": [0], "attempts": 3}
    assert ended_at(t, 2 * (8 * CHAR + 1_000_000_000) + LineFormat().transaction_ns(8, 7))
    assert slave.stats["requests"] == 3
    faults.inject("no_reply", 3)
    link.submit(read_output_hz(profile), t)
    result, t2 = poll_until(link, t)
    assert result["status"] == NO_RESPONSE and result["attempts"] == 3
    assert ended_at(t2, t + 3 * (8 * CHAR + 1_000_000_000))
    assert slave.stats["requests"] == 6


def test_a_reply_later_than_resp_to_is_not_taken_and_the_next_send_drops_it():
    """Issue 11, item 7: a reply 1500 ms late was accepted as OK at 1.53 s."""
    faults = Faults(FaultConfig(late_ms=1500))
    slave, link = slave_link(faults, retries=2, resp_timeout_ms=1000)
    profile = slave.profile
    faults.inject("late_reply")
    link.submit(read_output_hz(profile), 0)
    result, t = poll_until(link, 0)
    assert result["attempts"] == 2 and result["status"] == 0
    assert ended_at(t, 8 * CHAR + 1_000_000_000 + LineFormat().transaction_ns(8, 7))  # the retry's answer
    assert link.stats.stray_replies == 0
    # the late reply is still on its way; a request sent after it began to arrive drops it
    link.submit(read_output_hz(profile), 1_600_000_000)
    result, _ = poll_until(link, 1_600_000_000)
    assert result["attempts"] == 1 and link.stats.stray_replies == 1


def test_a_silent_drive_gives_80c8_after_retries():
    slave, link = slave_link(Faults(FaultConfig(no_reply=1.0)), retries=3, resp_timeout_ms=200)
    link.submit(read_output_hz(slave.profile), 0)
    result, t = poll_until(link, 0)
    assert result == {"status": 0x80C8, "values": [], "attempts": 4}
    assert ended_at(t, 4 * (8 * CHAR + 200_000_000)) and slave.stats["requests"] == 4


PYMODBUS_QUIET = """
import json, time
from drive_sim.pty import open_pty_pair
from plc.modbus_link import Request, SerialLink, decode_reply
from plc.rtu_line import with_crc
body = bytes([1, 3, 4, 0, 1])  # announces 4 data bytes, carries 2
bad = decode_reply(Request(1, 3, 0, 2), with_crc(body))
pair = open_pty_pair()  # nobody serves it: a silent drive
link = SerialLink(pair.path, retries=1, resp_timeout_ms=100)
link.submit(Request(1, 3, 0, 1), 0)
while (r := link.poll(0)) is None:
    time.sleep(0.01)
link.close()
print(json.dumps([bad["status"], r]))
"""


def test_pymodbus_words_never_reach_stderr():
    """Issue 11, item 12: the technician reads the project's words, not pymodbus's, on the project's retries.

    In a process of its own: pytest's log capture would hide what Python's last-resort
    handler prints there ("No response received after 0 retries", "Unable to decode frame").
    """
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    repo = Path(__file__).resolve().parents[2]
    env = {**os.environ, "PYTHONPATH": str(repo)}
    done = subprocess.run([sys.executable, "-c", PYMODBUS_QUIET], cwd=repo, env=env, capture_output=True,
                          text=True, timeout=30)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == [0x8386, {"status": 0x80C8, "values": [], "attempts": 2}]
    assert done.stderr == ""


SCENARIOS = [  # (faults queued for the next replies, request offset from FREQ_OUT's base, status, attempts)
    ((), 0, 0, 1),
    ((("no_reply", 1),), 0, 0, 2),
    ((("no_reply", 3),), 0, NO_RESPONSE, 3),
    ((("exception_reply", 1),), 0, 0, 2),          # 06 busy: asked again, then answered
    ((("exception_reply", 3),), 0, NO_RESPONSE, 3),
    ((("late_reply", 1),), 0, 0, 2),               # later than RESP_TO: not taken, the retry's is
    ((("crc_error", 1),), 0, CRC_ERROR, 1),
    ((("wrong_id", 1),), 0, WRONG_SLAVE, 1),
    ((), 1, EXC_02, 1),                            # not an ADI's base register
]


def _script(submit_and_wait, slave: RtuSlave) -> list[tuple]:
    out = []
    for faults, offset, _, _ in SCENARIOS:
        for kind, times in faults:
            slave.faults.inject(kind, times)
        before = slave.stats["requests"]
        r = submit_and_wait(Request(1, 3, slave.profile.base_address(slave.profile.field(Role.output_hz)) + offset, 1))
        out.append((r["status"], r["attempts"], slave.stats["requests"] - before))
    return out


@pytest.mark.serial
def test_the_serial_and_the_in_process_link_agree_on_every_fault():
    """Issue 11, item 7: the in-process link follows RESP_TO and RETRIES exactly as the serial link does.

    The same script of faults against the same drive: once in virtual time, once over a pty
    pair to the paced RTU server in real time (RESP_TO 250 ms, late replies 400 ms).
    """
    from drive_sim.pty import open_pty_pair
    from drive_sim.server import RtuServer

    def slave() -> RtuSlave:
        drive = Drive(load_profile("nfo-sinus"), watchdog_ms=0, initial_mode="bus")
        return RtuSlave(drive, 1, Faults(FaultConfig(late_ms=400)))

    virtual_slave = slave()
    link = InProcessLink(virtual_slave.handle_frame, LineFormat(), retries=2, resp_timeout_ms=250)
    clock = [0]

    def in_process(req):
        clock[0] += 500_000_000  # leave a late reply time to come and go, as below
        link.submit(req, clock[0])
        r, clock[0] = poll_until(link, clock[0])
        return r

    expected = [(status, attempts, attempts) for _, _, status, attempts in SCENARIOS]
    assert _script(in_process, virtual_slave) == expected

    import time

    wire_slave = slave()
    pair = open_pty_pair()
    stop = threading.Event()
    server = RtuServer(pair.fd, wire_slave, LineFormat(9600), t15_slack_ns=1_000_000)
    thread = threading.Thread(target=server.serve, args=(stop,), daemon=True)
    thread.start()
    serial = SerialLink(pair.path, LineFormat(), retries=2, resp_timeout_ms=250)

    def over_the_wire(req):
        time.sleep(0.5)
        serial.submit(req, 0)
        deadline = time.monotonic() + 5
        while (r := serial.poll(0)) is None:
            assert time.monotonic() < deadline, "the serial link never answered"
            time.sleep(0.002)
        return r

    try:
        # Once the server answers, its reader is running: on a loaded machine the first
        # requests could otherwise wait in the pty together and arrive as one burst.
        assert over_the_wire(Request(1, 3, wire_slave.profile.base_address(
            wire_slave.profile.field(Role.output_hz)), 1))["status"] == 0
        before = (serial.stats.stray_replies, serial.stats.busy_replies)
        assert _script(over_the_wire, wire_slave) == expected
    finally:
        serial.close()
        stop.set()
        thread.join(timeout=2)
        pair.close()
    after = (serial.stats.stray_replies, serial.stats.busy_replies)
    # the late reply, dropped before a send; four busy replies asked again
    assert (link.stats.stray_replies, link.stats.busy_replies) == (1, 4)
    assert (after[0] - before[0], after[1] - before[1]) == (1, 4)


def test_a_busy_drive_is_asked_again_and_drive_fault_stays_dark(h, tags):
    """Issue 11, item 6: exception 06 is no drive fault. It used to light Drive_Fault and refuse the start."""
    s = h.session(tags, h.program((25, 500)))
    s.slave.faults = Faults(FaultConfig(exception_code=6))
    s.start()
    h.press(s, "Init_Button")
    s.run_for(0.3)
    h.press(s, "Program_Button")
    s.slave.faults.inject("exception_reply", 2)  # the next two requests: "busy"
    h.press(s, "Start_Button")
    s.run_for(4)
    cpu = s.cpu
    assert not cpu.read("Drive_Fault") and not cpu.read("Start_Refused") and not cpu.read("Comm_Fault")
    assert s.drive.running and cpu.read("Program_Active")
    assert 0x8384 not in s.master.by_status
    assert s.slave.faults.counts["exception_reply"] == 2 and s.port.link.stats.busy_replies == 2


def test_a_silent_drive_stops_the_program_for_comm_loss_in_virtual_time(h, tags):
    s = h.session(tags, h.program((35, 500)))
    h.start_program(s)
    s.run_for(2)
    assert s.drive.running and s.cpu.read("Program_Active")
    s.slave.faults = Faults(FaultConfig(no_reply=1.0))  # it hears, acts, and never answers
    t0 = s.elapsed_s
    s.run_for(3 * (1.0 + 0.01) + 0.2)
    assert s.master.by_status.get(0x80C8, 0) >= 1
    assert s.cpu.read("Comm_Fault") and not s.cpu.read("Program_Active")
    stop = s.observer.stops[-1]
    assert stop["reason"] == "comm loss" and stop["t_s"] - t0 <= 3 * 1.01 + 0.1


def test_a_serial_port_that_cannot_be_opened_is_a_clear_error_at_start(capsys):
    with pytest.raises(ValueError, match="serial port '/dev/ttyNOPE9'"):
        SerialLink("/dev/ttyNOPE9")
    from job.run_cli import main

    assert main(["--port", "/dev/ttyNOPE9", "--emulated-drive", "-q", "--no-trace"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("camdrum run: serial port '/dev/ttyNOPE9'") and "Traceback" not in err
