"""The slave on a pseudo-terminal pair, driven by pymodbus's serial client (8N1)."""
from __future__ import annotations

import os
import select
import time
import tty

import pytest
from pymodbus.client import ModbusSerialClient

from drive_sim import rtu
from drive_sim.faults import FaultConfig, Faults
from drive_sim.profile import Role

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
    w = c.write_registers(nfo.base_address(nfo.field(Role.preset_7)), [555], device_id=1)
    assert not w.isError() and slave.drive.presets_hz[6] == pytest.approx(55.5)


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
    line = rtu.LineFormat(9600, "N", 1)
    fd = _raw(path)
    try:
        req = rtu.read_request(1, nfo.base_address(nfo.field(Role.current_a)), 2)
        before = time.monotonic_ns()   # taken before the write: a strict lower bound however we are scheduled
        os.write(fd, req)
        got, stamps = _read_reply(fd, 9)
        assert len(got) == 9 and rtu.crc_ok(got)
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
        assert len(got) == 7 and rtu.crc_ok(got)
    finally:
        os.close(fd)
    assert slave.faults.counts["late_reply"] == 1
