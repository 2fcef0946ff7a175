"""S7 communication through python-snap7's client, a second S7 implementation no one here wrote."""
from __future__ import annotations

import socket
import struct

import pytest
import snap7
from snap7.error import S7Error
from snap7.type import Area

from plc.comm import s7pdu


def client(servers, slot: int = 1) -> snap7.Client:
    c = snap7.Client()
    c.connect("127.0.0.1", 0, slot, servers.endpoints["s7"][1])
    return c


@pytest.fixture
def s7(doors):
    c = client(doors)
    yield c
    c.disconnect()


def test_reads_each_area_as_the_last_cycle_left_it(s7, plc):
    plc.cpu.io.set_input("%I0.0", True)
    plc.wait_scans(3)
    counter = struct.unpack(">h", s7.read_area(Area.MK, 0, 30, 2))[0]
    assert abs(counter - plc.cpu.read("Counter")) <= 2          # it counts every fifth scan
    assert s7.read_area(Area.PE, 0, 0, 1)[0] & 1 == 1
    assert struct.unpack(">h", s7.db_read(2, 8, 2))[0] == 3
    assert len(s7.read_area(Area.MK, 0, 0, 100)) == 100         # any M byte, tagged or not
    plc.cpu.io.set_input("%I0.0", False)


def test_multi_variable_read_takes_one_image(s7):
    s7.use_optimizer = False                                     # one request with several items
    ok, data = s7.read_multi_vars([
        {"area": Area.MK, "start": 30, "size": 2},
        {"area": Area.DB, "db_number": 2, "start": 8, "size": 2},
        {"area": Area.PA, "start": 0, "size": 2},
    ])
    assert ok == 0 and [len(d) for d in data] == [2, 2, 2]
    assert struct.unpack(">h", data[1])[0] == 3


def test_write_lands_at_the_start_of_the_next_cycle_and_in_the_audit_log(s7, plc, comm_dir):
    before = len(plc.audit)
    s7.write_area(Area.MK, 0, 20, bytearray(struct.pack(">i", 4321)))
    (queued_at, record), = plc.audited(since=before, via="s7", tag="Count_Limit", new=4321)
    assert record["result"] == "written" and record["remote"].startswith("127.0.0.1:")
    plc.wait_scans(3)
    (scan, _), = [x for x in plc.landed("Count_Limit") if x[1] == 4321]
    assert scan in (queued_at + 1, queued_at + 2)
    assert plc.cpu.read("Count_Limit") == 4321
    assert '"tag":"Count_Limit"' in (comm_dir / "state" / "audit.jsonl").read_text()


def test_bit_write_changes_that_bit_only(s7, plc):
    s7.write_area(Area.MK, 0, 10 * 8 + 0, bytearray([1]), snap7.type.WordLen.Bit)
    plc.wait_scans(3)
    assert plc.cpu.read("Start_Button") is True and plc.cpu.read("Running") is True
    s7.write_area(Area.MK, 0, 10 * 8 + 0, bytearray([0]), snap7.type.WordLen.Bit)
    plc.wait_scans(3)
    assert plc.cpu.read("Start_Button") is False


@pytest.mark.parametrize("area, db, start, data, code", [
    (Area.MK, 0, 30, b"\x00\x07", "0x03"),                  # Counter is read-only
    (Area.MK, 0, 22, b"\x00\x07", "0x05"),                  # half of Count_Limit
    (Area.MK, 0, 500, b"\x01", "0x03"),                     # no tag there
    (Area.DB, 3, 0, b"\x00\x01", "0x05"),                   # DB3 has optimised access
    (Area.DB, 9, 0, b"\x00\x01", "0x0a"),                   # no DB9
    (Area.DB, 2, 0, struct.pack(">f", 99.0), "0x03"),       # above Setpoint_kmh's limit
])
def test_refused_writes_give_the_cpus_codes_and_are_audited(s7, plc, area, db, start, data, code):
    before = len(plc.audit)
    with pytest.raises(S7Error, match=code):
        s7.write_area(area, db, start, bytearray(data))
    (_, refusal), *_ = plc.audited(since=before, via="s7", result="refused")
    assert refusal["reason"] and refusal["remote"].startswith("127.0.0.1:")


@pytest.mark.parametrize("area, db, start, size, code", [
    (Area.DB, 3, 0, 2, "0x05"),     # optimised
    (Area.DB, 7, 0, 2, "0x0a"),     # does not exist
    (Area.DB, 2, 14, 4, "0x05"),    # past the end of DB2 (16 bytes)
    (Area.MK, 0, 8190, 4, "0x05"),  # past the end of M
])
def test_refused_reads(s7, area, db, start, size, code):
    with pytest.raises(S7Error, match=code):
        s7.read_area(area, db, start, size)


def test_put_get_off_refuses_every_job_with_8104(closed_doors):
    c = client(closed_doors)
    try:
        for call in (lambda: c.read_area(Area.MK, 0, 0, 2), lambda: c.db_read(2, 0, 4),
                     lambda: c.write_area(Area.MK, 0, 20, bytearray(4))):
            with pytest.raises(S7Error, match="class=0x81, code=0x04"):
                call()
    finally:
        c.disconnect()


@pytest.mark.parametrize("which", ["read_only_doors", "lab_doors"])
def test_read_only_door_serves_reads_and_refuses_writes(request, which, plc):
    c = client(request.getfixturevalue(which))
    try:
        assert len(c.read_area(Area.MK, 0, 20, 4)) == 4
        with pytest.raises(S7Error, match="0x03"):
            c.write_area(Area.MK, 0, 20, bytearray(struct.pack(">i", 5)))
        assert plc.cpu.read("Count_Limit") != 5
    finally:
        c.disconnect()


def test_other_rack_or_slot_is_refused(doors):
    with pytest.raises((S7Error, OSError)):
        client(doors, slot=3)
    assert len(client(doors, slot=0).read_area(Area.MK, 0, 0, 1)) == 1   # the S7-1200 takes 0 and 1


def test_stop_and_block_functions_are_not_available(s7):
    with pytest.raises(S7Error, match="class=0x81, code=0x04"):
        s7.plc_stop()


def test_malformed_job_gets_a_header_error(doors):
    with socket.create_connection(("127.0.0.1", doors.endpoints["s7"][1]), timeout=5) as sock:
        cr = bytes.fromhex("0300001611e00000000100c0010ac1020100c2020101")
        sock.sendall(cr)
        assert sock.recv(64)[5] == 0xD0                           # connection confirm
        job = bytearray(s7pdu.read_job(1, [(0x02, 2, 0, 0x83, 0, 0)]))
        job[8] += 1                                                # a data length the job does not have
        sock.sendall(struct.pack(">BBH", 3, 0, 7 + len(job)) + b"\x02\xf0\x80" + bytes(job))
        reply = sock.recv(64)[7:]
        assert reply[1] == s7pdu.ACK and reply[10:12] != b"\x00\x00"


def test_a_second_server_cannot_take_the_same_port(doors, plc):
    """python-snap7 listens with SO_REUSEPORT: a second PLC on the port would get half the clients."""
    from plc.comm.config import CommConfig
    from plc.comm.servers import CommError, CommServers

    taken = ("127.0.0.1", doors.endpoints["s7"][1])
    second = CommServers(plc.cpu, CommConfig(), s7=taken, state=doors.state)
    try:
        with pytest.raises(CommError, match=rf"S7: cannot listen on 127\.0\.0\.1:{taken[1]}"):
            second.start()
    finally:
        second.stop()
