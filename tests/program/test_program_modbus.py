"""Modbus_Master and Modbus_Comm_Load: S7-1200 semantics against a scripted link."""
from __future__ import annotations

import pytest
from hypothesis import given, settings, strategies as st

from plc.modbus import Modbus_Comm_Load, Modbus_Master, Port, map_request
from plc.modbus_link import InProcessLink, Request, decode_reply, encode_request
from plc.rtu_line import LineFormat, crc16, with_crc

# STATUS words as the S7-1200 manual writes them (SPEC §3), never the module's own constants:
# a STATUS changed in the code must fail here.
BAD_STATION, BAD_MODE, BAD_DATA_ADDR, BAD_LENGTH, BAD_POINTER = 0x8186, 0x8188, 0x8189, 0x818A, 0x818C
NO_RESPONSE, PORT_BUSY, CRC_ERROR = 0x80C8, 0x8200, 0x8380
EXC_01, EXC_03, EXC_02, EXC_04_AND_ABOVE = 0x8381, 0x8382, 0x8383, 0x8384
WRONG_FUNCTION, WRONG_SLAVE, ECHO_MISMATCH = 0x8386, 0x8387, 0x8388

CYCLE_NS = 5_000_000


class Reply:
    def __init__(self, frame: bytes, delay_ns: int = 0) -> None:
        self.frame, self.delay_ns = frame, delay_ns


def rtu(body: bytes) -> bytes:
    return with_crc(body)


class EchoSlave:
    """Slave 1 holding 100 registers (value = address) and 100 coils; answers every request."""

    def __init__(self, exception: int | None = None) -> None:
        self.frames: list[tuple[bytes, int]] = []
        self.exception = exception

    def __call__(self, frame: bytes, now_ns: int):
        self.frames.append((frame, now_ns))
        sid, fc = frame[0], frame[1]
        if sid != 1:
            return None
        if self.exception is not None:
            return Reply(rtu(bytes([1, fc | 0x80, self.exception])))
        addr, n = int.from_bytes(frame[2:4], "big"), int.from_bytes(frame[4:6], "big")
        if fc in (3, 4):
            data = b"".join((addr + i).to_bytes(2, "big") for i in range(n))
            return Reply(rtu(bytes([1, fc, 2 * n]) + data))
        if fc in (1, 2):
            nbytes = (n + 7) // 8
            return Reply(rtu(bytes([1, fc, nbytes]) + bytes([0x55] * nbytes)))
        return Reply(rtu(frame[:6]))  # FC5/6/15/16 echo address and value / count


def master_on(slave, **link_kw):
    link = InProcessLink(slave, LineFormat(), **link_kw)
    port = Port(link)
    return Modbus_Master(port), link, port


def call(m, scan, req, mode=0, addr=40001, n=1, ptr="%MW100", mb=1):
    return m(scan, REQ=req, MB_ADDR=mb, MODE=mode, DATA_ADDR=addr, DATA_LEN=n, DATA_PTR=ptr)


def run_until_done(m, scan, max_calls=2000, **kw):
    """REQ pulse, then call until DONE or ERROR; return the number of calls that took."""
    call(m, scan, True, **kw)
    for i in range(max_calls):
        scan.now_ns += CYCLE_NS
        call(m, scan, False, **kw)
        if m.DONE or m.ERROR:
            return i + 1
    raise AssertionError("no DONE or ERROR")


def oracle_function(mode: int, addr: int, n: int) -> int | None:
    """The function-code table of the S7-1200 manual, written out case by case (or the error word)."""
    table = [
        (range(1, 10000), {0: 1, 1: 5 if n == 1 else 15, 2: 15}),
        (range(10001, 20000), {0: 2}),
        (range(30001, 40000), {0: 4}),
        (range(40001, 50000), {0: 3, 1: 6 if n == 1 else 16, 2: 16}),
        (range(400001, 465536), {0: 3, 1: 6 if n == 1 else 16, 2: 16}),
    ]
    for span, modes in table:
        if addr in span:
            if mode not in modes:
                return BAD_MODE
            return BAD_DATA_ADDR if addr + n - 1 > span[-1] else modes[mode]
    return BAD_DATA_ADDR


@settings(max_examples=300, deadline=None)
@given(mode=st.integers(0, 2),
       addr=st.one_of(st.integers(1, 9999), st.integers(10001, 19999), st.integers(30001, 39999),
                      st.integers(40001, 49999), st.integers(400001, 465535)),
       n=st.integers(1, 8))
def test_data_addr_selects_the_function_code(mode, addr, n):
    expected = oracle_function(mode, addr, n)
    got = map_request(mode, addr, n)
    if expected in (BAD_MODE, BAD_DATA_ADDR):
        assert got == expected
    else:
        assert got.function == expected
        base = next(b for b in (400001, 40001, 30001, 10001, 1) if addr >= b)
        assert got.address == addr - base


@settings(max_examples=200, deadline=None)
@given(mode=st.integers(-3, 6), addr=st.integers(0, 500000), n=st.integers(-2, 2100), mb=st.integers(-5, 300))
def test_parameter_errors_end_the_request_at_once(mode, addr, n, mb):
    scan = FakeScanLocal()
    slave = EchoSlave()
    m, link, _ = master_on(slave)
    call(m, scan, True, mode=mode, addr=addr, n=n, mb=mb, ptr="%M200.0" if addr < 20000 else "%MW100")
    mapping = map_request(mode, addr, n)
    if not 0 <= mb <= 247:
        assert m.ERROR and m.STATUS == BAD_STATION
    elif isinstance(mapping, int):
        assert m.ERROR and m.STATUS == mapping
        assert mapping in (BAD_MODE, BAD_DATA_ADDR, BAD_LENGTH)
    elif mb == 0 and mode == 0:
        assert m.ERROR and m.STATUS == BAD_STATION
    else:
        assert m.BUSY and not m.ERROR
    if m.ERROR:
        assert not m.BUSY and link.stats.transactions == 0


def test_length_limits():
    assert map_request(0, 40001, 125).function == 3
    assert map_request(0, 40001, 126) == BAD_LENGTH
    assert map_request(1, 40001, 124) == BAD_LENGTH
    assert map_request(0, 1, 2000).function == 1
    assert map_request(0, 49999, 2) == BAD_DATA_ADDR
    assert map_request(0, 0, 1) == BAD_DATA_ADDR
    assert map_request(1, 30001, 1) == BAD_MODE
    assert map_request(3, 40001, 1) == BAD_MODE


@settings(max_examples=60, deadline=None)
@given(reqs=st.lists(st.booleans(), min_size=5, max_size=150),
       delay_ms=st.integers(0, 40), n=st.integers(1, 4))
def test_done_and_error_pulse_for_one_scan_and_one_request_at_a_time(reqs, delay_ms, n):
    """Random REQ patterns: each started request ends in exactly one DONE or ERROR, each one call long."""
    scan = FakeScanLocal()

    def slave(frame, now_ns):
        r = EchoSlave()(frame, now_ns)
        return Reply(r.frame, delay_ms * 1_000_000)

    m, link, _ = master_on(slave)
    previous_pulse = False
    started = ended = 0
    for req in reqs + [False] * 50:
        was_busy = m.BUSY
        call(m, scan, req, n=n)
        started += int(m.BUSY and not was_busy)
        pulse = m.DONE or m.ERROR
        assert not (m.DONE and m.ERROR)
        assert not (pulse and previous_pulse), "DONE/ERROR lasted more than one call"
        assert not (pulse and m.BUSY)
        ended += int(pulse)
        previous_pulse = pulse
        scan.now_ns += CYCLE_NS
    assert started == ended == link.stats.transactions


class FakeScanLocal:
    def __init__(self):
        self.mem, self.now_ns = {}, 0

    def __getitem__(self, k):
        return self.mem.get(k, 0)

    def __setitem__(self, k, v):
        self.mem[k] = v

    def external(self, key, poll):
        return poll()


@settings(max_examples=40, deadline=None)
@given(pattern=st.lists(st.tuples(st.booleans(), st.booleans()), min_size=5, max_size=120))
def test_two_masters_on_one_port_get_busy_never_a_second_request(pattern):
    """Only one request per port is ever in flight; the other instance gets 16#8200."""
    scan = FakeScanLocal()
    link = InProcessLink(EchoSlave(), LineFormat())
    port = Port(link)
    a, b = Modbus_Master(port, "a"), Modbus_Master(port, "b")
    for ra, rb in pattern + [(False, False)] * 40:
        call(a, scan, ra)
        b_edge = rb and not b._req
        call(b, scan, rb)
        assert not (a.BUSY and b.BUSY)
        if b_edge and a.BUSY:
            assert b.ERROR and b.STATUS == PORT_BUSY  # b's edge while a holds the port
        scan.now_ns += CYCLE_NS
    # InProcessLink raises on a second submit, so reaching here proves the port was never double-booked.
    assert link.stats.transactions == a.by_status.get(0, 0) + b.by_status.get(0, 0)


def test_a_second_master_on_a_busy_port_gets_8200_at_once(scan):
    link = InProcessLink(EchoSlave(), LineFormat())
    port = Port(link)
    a, b = Modbus_Master(port, "a"), Modbus_Master(port, "b")
    call(a, scan, True)
    call(b, scan, True)
    assert a.BUSY and b.ERROR and b.STATUS == 0x8200 and not b.BUSY
    assert link.stats.transactions == 1


def test_read_lands_in_data_ptr_and_write_takes_it_from_there(scan):
    slave = EchoSlave()
    m, link, _ = master_on(slave)
    run_until_done(m, scan, addr=40011, n=3, ptr="%DB2.DBW4")
    assert m.DONE
    assert [scan.mem[f"%DB2.DBW{4 + 2 * i}"] for i in range(3)] == [10, 11, 12]
    scan.mem["%MW50"], scan.mem["%MW52"] = 0x1234, 0xBEEF
    run_until_done(m, scan, mode=1, addr=40021, n=2, ptr="%MW50")
    frame = slave.frames[-1][0]
    assert frame[1] == 16 and frame[7:11] == bytes.fromhex("1234beef")
    scan.mem["%M7.3"] = 1
    run_until_done(m, scan, mode=1, addr=17, n=1, ptr="%M7.3")
    assert slave.frames[-1][0][1:6] == bytes([5, 0, 16, 0xFF, 0])


def test_data_ptr_must_fit_the_data(scan):
    m, _, _ = master_on(EchoSlave())
    call(m, scan, True, addr=40001, ptr="%M4.0")
    assert m.ERROR and m.STATUS == BAD_POINTER
    call(m, scan, False)
    call(m, scan, True, addr=1, ptr="%MW4")
    assert m.ERROR and m.STATUS == BAD_POINTER
    call(m, scan, False)
    call(m, scan, True, addr=40001, ptr="%QW0")
    assert m.ERROR and m.STATUS == BAD_POINTER


@pytest.mark.parametrize("code,status", [(1, 0x8381), (2, 0x8383), (3, 0x8382), (4, 0x8384), (5, 0x8384),
                                         (7, 0x8384), (11, 0x8384)])
def test_exception_replies(scan, code, status):
    slave = EchoSlave(exception=code)
    m, link, _ = master_on(slave)
    run_until_done(m, scan)
    assert m.ERROR and m.STATUS == status
    assert link.stats.attempts == 1 and len(slave.frames) == 1  # a refusal is final: no retry


def test_a_busy_slave_is_asked_again_after_resp_to_and_counts_as_silent_after_retries(scan):
    """Exception 06 is retried within RETRIES, each retry when the busy attempt's RESP_TO is over."""
    slave = EchoSlave(exception=6)
    m, link, _ = master_on(slave, retries=2, resp_timeout_ms=1000)
    calls = run_until_done(m, scan)
    assert m.ERROR and m.STATUS == 0x80C8
    assert len(slave.frames) == 3 and link.stats.busy_replies == 3
    sends = [t for _, t in slave.frames]  # when each request's last byte arrived
    assert [b - a for a, b in zip(sends, sends[1:])] == [1_000_000_000 + 8 * LineFormat().char_ns] * 2
    assert 2_000_000_000 < calls * CYCLE_NS < 2_100_000_000  # the last busy reply ends it at once


@pytest.mark.parametrize("damage,status", [
    (lambda f: f[:-1] + bytes([f[-1] ^ 1]), CRC_ERROR),
    (lambda f: rtu(bytes([2]) + f[1:-2]), WRONG_SLAVE),
    (lambda f: rtu(bytes([1, 4]) + f[2:-2]), WRONG_FUNCTION),
])
def test_damaged_replies(scan, damage, status):
    m, link, _ = master_on(EchoSlave())
    link.tamper = damage
    run_until_done(m, scan)
    assert m.ERROR and m.STATUS == status


def test_write_echo_mismatch(scan):
    m, link, _ = master_on(EchoSlave())
    link.tamper = lambda f: rtu(f[:4] + bytes([0, 9]))
    scan.mem["%MW100"] = 7
    run_until_done(m, scan, mode=1)
    assert m.ERROR and m.STATUS == ECHO_MISMATCH


def test_no_response_after_retries_takes_retries_plus_one_timeouts(scan):
    slave = EchoSlave()
    m, link, _ = master_on(slave, retries=2, resp_timeout_ms=1000)
    link.offline = True
    calls = run_until_done(m, scan)
    assert m.ERROR and m.STATUS == NO_RESPONSE
    assert link.stats.attempts == 3
    wire = 8 * LineFormat().char_ns
    elapsed = calls * CYCLE_NS
    assert 3 * (1_000_000_000 + wire) <= elapsed < 3 * (1_000_000_000 + wire) + 2 * CYCLE_NS
    assert slave.frames == []  # offline: nothing reached the slave


def test_broadcast_write_is_done_without_reply(scan):
    slave = EchoSlave()
    m, link, _ = master_on(slave)
    run_until_done(m, scan, mode=1, mb=0)
    assert m.DONE and link.stats.broadcasts == 1


def test_comm_load_configures_the_link_once_per_edge(scan):
    link = InProcessLink(EchoSlave())
    load = Modbus_Comm_Load(Port(link))
    load.RETRIES, load.RESP_TO = 4, 250
    load(scan, REQ=True, PORT=1, BAUD=19200, PARITY=2)
    assert load.DONE and link.line == LineFormat(19200, "E") and link.retries == 4
    assert link.resp_timeout_ns == 250_000_000
    load(scan, REQ=True, PORT=1, BAUD=19200, PARITY=2)
    assert not load.DONE
    load(scan, REQ=False, PORT=1, BAUD=9600, PARITY=0)
    load(scan, REQ=True, PORT=1, BAUD=1234, PARITY=0)
    assert load.ERROR and load.STATUS == 0x8181
    load(scan, REQ=False, PORT=1, BAUD=9600, PARITY=0)
    load(scan, REQ=True, PORT=1, BAUD=9600, PARITY=3)
    assert load.ERROR and load.STATUS == 0x8182


def test_reply_reaches_the_block_through_external(scan):
    m, _, _ = master_on(EchoSlave())
    run_until_done(m, scan, addr=40003)
    assert scan.externals == [("modbus:1:Modbus_Master", {"status": 0, "values": [2], "attempts": 1})]


def test_replay_feeds_the_recorded_reply_without_a_link(scan):
    """In replay the block never polls: the recorded result completes the request."""
    m = Modbus_Master(Port(None))
    recorded = iter([None, None, {"status": 0, "values": [321], "attempts": 1}])

    class Replay(FakeScanLocal):
        def external(self, key, poll):
            return next(recorded)

    r = Replay()
    call(m, r, True)
    for _ in range(3):
        call(m, r, False)
    assert m.DONE and r.mem["%MW100"] == 321


def test_codec_round_trip_and_crc_check_value():
    assert crc16(b"123456789") == 0x4B37 and with_crc(b"123456789")[-2:] == bytes([0x37, 0x4B])  # low byte first
    req = Request(1, 3, 0x294, 1)
    frame = encode_request(req)
    assert frame[:6] == bytes([1, 3, 0x02, 0x94, 0, 1])
    assert decode_reply(req, rtu(bytes([1, 3, 2, 0, 3]))) == {"status": 0, "values": [3]}
