"""Properties of the doors' parts without sockets: the S7 PDUs, the access rules, the image, the batch write."""
from __future__ import annotations

import struct
import threading
import time

import pytest
from hypothesis import given, settings, strategies as st
from snap7.datatypes import S7Area, S7WordLen
from snap7.s7protocol import S7Protocol

from plc.clock import VirtualClock
from plc.comm import access, s7pdu, s7szl
from plc.comm.access import AccessRules, Refused
from plc.comm.config import CommConfig
from plc.comm.image import ImageReader, ImageWriter
from plc.cpu import CPU
from plc.errors import PLCError
from plc.io import MemoryIO
from plc.memory import TYPES
from plc.program import Program

ELEMENTS = {S7WordLen.BYTE: 1, S7WordLen.WORD: 2, S7WordLen.INT: 2, S7WordLen.DWORD: 4,
            S7WordLen.DINT: 4, S7WordLen.REAL: 4}
CONFIG = CommConfig.model_validate({"data_blocks": {3: {"optimised": True}}})


# -- the system status lists, against python-snap7's client-side encoder and decoder -------

@given(st.integers(0, 0xFFFF), st.integers(0, 0xFFFF))
def test_szl_requests_parse_as_python_snap7_builds_them(szl_id, index):
    job = s7szl.parse_userdata(S7Protocol().build_read_szl_request(szl_id, index))
    assert (job.kind, job.group, job.subfunction) == (s7szl.REQUEST, s7szl.GROUP_CPU, s7szl.READ_SZL)
    assert struct.unpack(">HH", job.data) == (szl_id, index)


@given(st.binary(max_size=2000), st.integers(32, 960))
def test_fragments_fit_the_pdu_and_join_to_the_list(data, pdu):
    parts = s7szl.fragments(data, pdu)
    assert b"".join(parts) == data and all(26 + len(p) <= pdu for p in parts)


@pytest.mark.parametrize("mode", ["RUN", "STOP", "STARTUP"])
def test_every_list_has_the_records_its_header_promises(mode):
    status = s7szl.CPUStatus(mode, "STOP", 1_700_000_000.0)
    for szl_id in s7szl.SUPPORTED:
        for index in (0x0000, 0x0001, 0x0004, 0x0007):
            found = s7szl.szl(szl_id, index, status, "PLC_1")
            if isinstance(found, int):
                assert found in (s7szl.INDEX_NOT_AVAILABLE, s7szl.SZL_NOT_AVAILABLE)
                continue
            size, count = struct.unpack(">HH", found[4:8])
            assert struct.unpack(">HH", found[:4]) == (szl_id, index) and len(found) == 8 + size * count
    reply = S7Protocol().parse_response(s7szl.reply(s7szl.parse_userdata(
        S7Protocol().build_read_szl_request(0x0424, 0)), s7szl.szl(0x0424, 0, status, "PLC_1")))
    assert reply["data"]["data"][11] & 0x0F == s7szl.MODE_CODE[mode]      # python-snap7 reads our reply back


# -- the PDUs, against python-snap7's own client-side encoder and decoder -------------------

@given(area=st.sampled_from([S7Area.PE, S7Area.PA, S7Area.MK, S7Area.DB]), db=st.integers(1, 65535),
       start=st.integers(0, 8191), word=st.sampled_from(list(ELEMENTS)), count=st.integers(1, 50))
def test_read_jobs_decode_as_python_snap7_encodes_them(area, db, start, word, count):
    job = s7pdu.parse_job(S7Protocol().build_read_request(area, db, start, word, count))
    (item,) = job.items
    assert (item.area_code, item.start, item.transport, item.count) == (area, start, word, count)
    assert item.nbytes == count * ELEMENTS[word]
    if area == S7Area.DB:
        assert item.db == db


@given(area=st.sampled_from([S7Area.MK, S7Area.DB]), start=st.integers(0, 8000),
       word=st.sampled_from(list(ELEMENTS)), count=st.integers(1, 20), seed=st.binary(min_size=80, max_size=80))
def test_write_jobs_decode_as_python_snap7_encodes_them(area, start, word, count, seed):
    data = seed[:count * ELEMENTS[word]]
    job = s7pdu.parse_job(S7Protocol().build_write_request(area, 2, start, word, data))
    (item,) = job.items
    assert job.function == s7pdu.WRITE and item.data == data and item.start == start


@given(payloads=st.lists(st.binary(min_size=1, max_size=30), min_size=1, max_size=8))
def test_read_replies_decode_with_python_snap7(payloads):
    reply = s7pdu.read_reply(7, [(s7pdu.OK, p, False) for p in payloads])
    protocol = S7Protocol()
    assert protocol.extract_multi_read_data(protocol.parse_response(reply), len(payloads)) == payloads


@given(items=st.lists(st.tuples(st.sampled_from([0x01, 0x02, 0x04, 0x06]), st.integers(1, 9),
                                st.integers(1, 99), st.sampled_from([0x81, 0x82, 0x83, 0x84]),
                                st.integers(0, 999), st.integers(0, 7)), min_size=1, max_size=6))
def test_our_write_jobs_round_trip(items):
    full = [(t, 1 if t == 0x01 else n, db, a, b, bit if t == 0x01 else 0,
             bytes(range(1 if t == 0x01 else n * s7pdu.ELEMENT_BYTES[t]))) for t, n, db, a, b, bit in items]
    job = s7pdu.parse_job(s7pdu.write_job(3, full))
    assert [(i.transport, i.count, i.db, i.area_code, i.start, i.bit, i.data) for i in job.items] == full


@pytest.mark.parametrize("cut", [1, 5, 13, 20])
def test_truncated_jobs_are_bad_jobs(cut):
    job = s7pdu.write_job(1, [(0x02, 4, 2, 0x84, 0, 0, b"abcd")])
    with pytest.raises(s7pdu.BadJob):
        s7pdu.parse_job(job[:-cut])


# -- the access rules -------------------------------------------------------------------------

def _snapshot(tags, fill: bytes = b"\x00"):
    class Fake:
        memory = tags.memory()
        scan_count, mode = 0, "RUN"
        clock = VirtualClock()
    for buf in Fake.memory.areas.values():
        buf[:] = (fill * len(buf))[:len(buf)]
    writer = ImageWriter(Fake)
    reader = ImageReader(writer.name, writer.layout)
    try:
        return reader.snapshot()
    finally:
        reader.close()
        writer.close()


@settings(max_examples=300, deadline=None)
@given(start=st.integers(8, 40), data=st.binary(min_size=1, max_size=8))
def test_a_byte_write_passes_only_onto_whole_writable_tags_within_limits(comm_tags, start, data):
    rules = AccessRules(comm_tags, CONFIG)
    snap = _snapshot(comm_tags)
    end = start + len(data)
    overlapping = [t for t in comm_tags if t.location.key == "M"
                   and t.location.byte < end and t.location.byte + t.location.nbytes > start]
    try:
        writes = rules.write_bytes(snap, "M", None, start, data)
    except Refused as exc:
        why = {
            access.UNTAGGED: any(not any(t.location.byte <= b < t.location.byte + t.location.nbytes for t in overlapping)
                                 for b in range(start, end)),
            access.READ_ONLY: any(t.access == "read" for t in overlapping),
            access.ADDRESS: any(t.location.byte < start or t.location.byte + t.location.nbytes > end for t in overlapping),
            access.LIMITS: True,
        }
        assert why[exc.kind], (exc.kind, exc.reason)
        return
    assert {w.tag for w in writes} == {t.name for t in overlapping}
    for w in writes:
        t = comm_tags[w.tag]
        a = t.location
        assert t.access == "read-write" and start <= a.byte and a.byte + a.nbytes <= end
        raw = data[a.byte - start:a.byte - start + a.nbytes]
        expected = bool(raw[0] >> a.bit & 1) if a.width == "X" else struct.unpack(TYPES[t.type].fmt, raw)[0]
        assert w.value == expected
        assert t.min is None or w.value >= t.min
        assert t.max is None or w.value <= t.max


@given(area=st.sampled_from(["I", "Q", "M", "DB"]), start=st.integers(0, 20), data=st.binary(min_size=1, max_size=6))
def test_read_only_rules_refuse_every_write(comm_tags, area, start, data):
    rules = AccessRules(comm_tags, CONFIG, read_only=True)
    with pytest.raises(Refused):
        rules.write_bytes(_snapshot(comm_tags), area, 2 if area == "DB" else None, start, data)


def test_reads_of_optimised_absent_and_outside_areas_are_refused(comm_tags):
    rules, snap = AccessRules(comm_tags, CONFIG), _snapshot(comm_tags, b"\x5a")
    assert rules.read(snap, "M", None, 8190, 2) == b"\x5a\x5a"
    for area, db, start, size, kind in [("DB", 3, 0, 2, access.ADDRESS), ("DB", 4, 0, 2, access.ABSENT),
                                        ("DB", 2, 15, 2, access.ADDRESS), ("I", None, 1023, 2, access.ADDRESS)]:
        with pytest.raises(Refused) as exc:
            rules.read(snap, area, db, start, size)
        assert exc.value.kind == kind


@given(value=st.one_of(st.floats(allow_nan=True), st.integers(-2**40, 2**40), st.booleans()))
def test_value_checks_match_the_cpus(comm_tags, value):
    """Whatever the rules pass, the CPU's own `queue_write` takes, stored as the rules said."""
    rules = AccessRules(comm_tags, CONFIG)
    cpu = CPU(Program([]), comm_tags, MemoryIO(), VirtualClock(10_000_000))
    for name in ("Setpoint_kmh", "Count_Limit", "Start_Button", "Test_Output"):
        try:
            stored = rules.check(name, value)
        except Refused:
            continue
        cpu.queue_write(name, stored)
        cpu.startup()
        cpu.scan()
        assert cpu.read(name) == stored


# -- the image: whole cycles only ---------------------------------------------------------------

def test_a_reader_never_sees_half_a_cycle(comm_tags):
    class Fake:
        memory = comm_tags.memory()
        scan_count, mode = 0, "RUN"
        clock = VirtualClock()
    writer = ImageWriter(Fake)
    reader = ImageReader(writer.name, writer.layout)
    stop = threading.Event()

    def cycles():
        k = 0
        while not stop.is_set():
            k = (k + 1) % 256
            for buf in Fake.memory.areas.values():
                buf[:] = bytes([k]) * len(buf)
            Fake.scan_count += 1
            writer.publish()
    thread = threading.Thread(target=cycles, daemon=True)
    thread.start()
    try:
        seen, deadline = set(), time.monotonic() + 10
        while len(seen) < 200 and time.monotonic() < deadline:
            snap = reader.snapshot()
            payload = snap.data[writer.layout.areas[0][1]:]
            assert payload.count(payload[0]) == len(payload), "a snapshot mixed two cycles"
            seen.add(snap.seq)
            time.sleep(0)                   # give the writer the interpreter now and then
        assert len(seen) == 200
    finally:
        stop.set()
        thread.join(timeout=5)
        reader.close()
        writer.close()


# -- the CPU's batch write ------------------------------------------------------------------------

@given(limit=st.integers(-10, 200_000), setpoint=st.floats(-5, 60, allow_nan=False))
def test_a_batch_lands_in_one_cycle_or_not_at_all(comm_tags, limit, setpoint):
    cpu = CPU(Program([]), comm_tags, MemoryIO(), VirtualClock(10_000_000))
    cpu.startup()
    batch = [("Start_Button", True), ("Count_Limit", limit), ("Setpoint_kmh", setpoint)]
    try:
        cpu.queue_writes(batch)
    except PLCError:
        cpu.scan()
        assert (cpu.read("Start_Button"), cpu.read("Count_Limit")) == (False, 0)
        return
    assert cpu.read("Start_Button") is False          # nothing before the next cycle
    cpu.scan()
    assert cpu.read("Start_Button") is True and cpu.read("Count_Limit") == limit
