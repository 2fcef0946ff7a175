"""The slave on a pseudo-terminal pair, driven by pymodbus's serial client (8N1)."""
from __future__ import annotations

import os
import select
import threading
import time
import tty

import pytest
from pymodbus.client import ModbusSerialClient

from drive_sim import rtu
from plc import rtu_line
from drive_sim.faults import FaultConfig, Faults
from rig.profile import Role

pytestmark = pytest.mark.serial


@pytest.fixture
def client(pty_server):
    path, slave, _ = pty_server
    c = ModbusSerialClient(path, baudrate=9600, parity="N", stopbits=1, bytesize=8, timeout=0.6, retries=0)
    assert c.connect()
    yield c, slave
    c.close()


def test_pymodbus_client_reads_and_writes(client, nfo):
    c, slave = client
    setp, out = (nfo.base_address(nfo.field(r)) for r in (Role.setpoint_hz, Role.output_hz))
    w = c.write_register(setp, 305, device_id=1)
    assert not w.isError() and slave.drive.setpoint_hz == pytest.approx(30.5)
    r = c.read_holding_registers(setp, count=1, device_id=1)
    assert r.registers == [305]
    r = c.read_input_registers(out, count=1, device_id=1)
    assert r.registers == [0]
    w = c.write_registers(nfo.base_address(nfo.field(Role.preset_7)), [5555], device_id=1)
    assert not w.isError() and slave.drive.presets_hz[6] == pytest.approx(55.55)


def test_pymodbus_client_sees_the_adi_exception(client, nfo):
    c, _ = client
    r = c.read_holding_registers(nfo.base_address(nfo.field(Role.output_hz)) + 1, count=1, device_id=1)
    assert r.isError() and r.exception_code == 2


def test_other_id_gets_no_answer_on_the_wire(client, nfo):
    c, slave = client
    with pytest.raises(Exception, match="No response"):
        c.read_holding_registers(nfo.base_address(nfo.field(Role.output_hz)), count=1, device_id=7)
    assert slave.stats["other_id"] == 1


def _raw(path):
    fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
    tty.setraw(fd)
    return fd


def _read_reply(fd, n, timeout_s=1.0):
    got, stamps, end = b"", [], time.monotonic() + timeout_s
    while len(got) < n and time.monotonic() < end:
        if select.select([fd], [], [], 0.05)[0]:
            chunk = os.read(fd, 256)
            got += chunk
            stamps += [time.monotonic_ns()] * len(chunk)
    return got, stamps


def test_reply_waits_t35_and_takes_character_time(pty_server, nfo):
    """Lower bounds only: the reply cannot come sooner than the wire allows."""
    path, _, _ = pty_server
    line = rtu_line.LineFormat(9600, "N", 1)
    fd = _raw(path)
    try:
        req = rtu.read_request(1, nfo.base_address(nfo.field(Role.current_a)), 2)
        before = time.monotonic_ns()   # taken before the write: a strict lower bound however we are scheduled
        os.write(fd, req)
        got, stamps = _read_reply(fd, 9)
        assert len(got) == 9 and rtu_line.crc_ok(got)
        # each byte appears when its stop bit would end: first after t3.5 + 1 character, last after 9
        assert stamps[0] - before >= line.t35_ns + line.char_ns
        assert stamps[-1] - before >= line.t35_ns + 9 * line.char_ns
    finally:
        os.close(fd)


def test_late_reply_waits_its_lateness_and_the_line_stays_usable(pty_server, nfo):
    path, slave, _ = pty_server
    slave.faults = Faults(FaultConfig(late_ms=200))
    slave.faults.inject("late_reply")
    late_ns = round(slave.faults.config.late_ms * 1e6)
    fd = _raw(path)
    try:
        req = rtu.read_request(1, nfo.base_address(nfo.field(Role.output_hz)), 1)
        before = time.monotonic_ns()
        os.write(fd, req)
        got, stamps = _read_reply(fd, 7, timeout_s=late_ns / 1e9 + 2)
        assert len(got) == 7 and stamps[0] - before >= late_ns
        os.write(fd, req)
        got, _ = _read_reply(fd, 7)
        assert len(got) == 7 and rtu_line.crc_ok(got)
    finally:
        os.close(fd)
    assert slave.faults.counts["late_reply"] == 1


class _StallingModel:
    """A drive model whose every step takes 50 ms of wall time: the serving loop is always late."""

    t_ns = 0

    def advance_to(self, t_ns: int) -> None:
        time.sleep(0.05)
        self.t_ns = t_ns


@pytest.fixture
def late_server(nfo):
    """An RtuServer whose loop wakes 50 ms late every time (model ticks every 1 ms take 50 ms each)."""
    from drive_sim.drive import Drive
    from drive_sim.pty import open_pty_pair
    from drive_sim.server import RtuServer
    from drive_sim.slave import RtuSlave

    pair = open_pty_pair()
    slave = RtuSlave(Drive(nfo, watchdog_ms=0, initial_mode="bus"), slave_id=1)
    server = RtuServer(pair.fd, slave, rtu_line.LineFormat(9600, "N", 1), _StallingModel(), tick_ns=1_000_000,
                       framing="strict", t15_slack_ns=0)
    stop = threading.Event()
    thread = threading.Thread(target=server.serve, args=(stop,), daemon=True)
    thread.start()
    fd = _raw(pair.path)
    yield fd, slave
    os.close(fd)
    stop.set()
    thread.join(timeout=2)
    pair.close()


def _two_writes(fd, first: bytes, second: bytes, apart_s: float, expect: int) -> bytes:
    """`first`, then `second` `apart_s` later (sleeping: the server shares our interpreter), then the replies."""
    os.write(fd, first)
    time.sleep(apart_s)
    os.write(fd, second)
    return _read_reply(fd, expect, timeout_s=2.0)[0]


def test_frames_apart_by_more_than_t35_are_not_merged_when_the_server_wakes_late(late_server, nfo):
    """Issue 11, item 5: the serving loop is 50 ms late, but the reader stamped each frame as it came.

    Up to three tries: on a loaded machine the pty itself may hand over both frames in one
    burst, which no receiver can split (docs/drive.md). Before the fix every try merged them.
    """
    fd, slave = late_server
    req = rtu.read_request(1, nfo.base_address(nfo.field(Role.output_hz)), 1)
    answer = rtu_line.with_crc(bytes([1, 3, 2, 0, 0]))
    for _ in range(3):
        if _two_writes(fd, bytes.fromhex("ff0055"), req, 0.02, 7) == answer:
            break
    else:
        pytest.fail(f"junk + request never came apart: {dict(slave.stats)}")
    assert slave.stats["too_short"] >= 1       # `ff 00 55` was a frame of its own
    for _ in range(3):
        if _two_writes(fd, req, req, 0.01, 14) == answer * 2:
            break
    else:
        pytest.fail(f"two requests 10 ms apart were merged: {dict(slave.stats)}")
