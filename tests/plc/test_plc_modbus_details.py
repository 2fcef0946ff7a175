"""Details of the Modbus instructions a mutation run found untested: start values, the parities
Modbus_Comm_Load takes, the counts of endings by STATUS, and the replay port's own count."""
from __future__ import annotations

import pytest

from plc.modbus import Modbus_Comm_Load, Modbus_Master, NullLink, Port
from plc.modbus_link import Request


class Scan:
    """The part of the scan context the instructions use."""

    def __init__(self) -> None:
        self.mem: dict[str, int] = {}
        self.now_ns = 0

    def __getitem__(self, key: str) -> int:
        return self.mem.get(key, 0)

    def __setitem__(self, key: str, value) -> None:
        self.mem[key] = value

    def external(self, key, poll):
        return poll()


class Recorder(NullLink):
    def __init__(self) -> None:
        super().__init__()
        self.lines = []

    def configure(self, line, retries, resp_timeout_ms) -> None:
        self.lines.append((line.baud, line.parity, retries, resp_timeout_ms))


def test_comm_load_starts_idle_with_the_cpus_defaults():
    c = Modbus_Comm_Load(Port())
    assert (c.DONE, c.ERROR, c.STATUS) == (False, False, 0)
    assert (c.RETRIES, c.RESP_TO) == (2, 1000)  # S7-1200 instance defaults


@pytest.mark.parametrize("parity,letter", [(0, "N"), (1, "O"), (2, "E")])
def test_comm_load_takes_no_odd_and_even_parity(parity, letter):
    """The S7 PARITY input (0 none, 1 odd, 2 even) becomes the line's one representation."""
    link = Recorder()
    c = Modbus_Comm_Load(Port(link))
    c(Scan(), REQ=True, PORT=1, BAUD=19200, PARITY=parity)
    assert c.DONE and not c.ERROR and link.lines == [(19200, letter, 2, 1000)]


@pytest.mark.parametrize("baud,parity,status", [(9600, 3, 0x8182), (12345, 0, 0x8181)])
def test_comm_load_refuses_a_bad_parity_or_baud_rate(baud, parity, status):
    """STATUS as the S7 manual gives it: 16#8181 baud rate, 16#8182 parity."""
    link = Recorder()
    c = Modbus_Comm_Load(Port(link))
    c(Scan(), REQ=True, PORT=1, BAUD=baud, PARITY=parity)
    assert c.ERROR and not c.DONE and c.STATUS == status and link.lines == []


def test_the_replay_port_counts_each_request_once():
    link = NullLink()
    for n in range(1, 4):
        link.submit(Request(1, 3, 0, 1), 0)
        assert link.stats.transactions == n


def test_endings_are_counted_by_status():
    """The exit summary's `master_by_status`: each failed request adds exactly one to its STATUS."""
    m = Modbus_Master(Port())
    s = Scan()
    for _ in range(3):
        m(s, REQ=True, MB_ADDR=0, MODE=0, DATA_ADDR=40001, DATA_LEN=1, DATA_PTR="%MW320")  # broadcast read
        m(s, REQ=False, MB_ADDR=0, MODE=0, DATA_ADDR=40001, DATA_LEN=1, DATA_PTR="%MW320")
    assert m.by_status == {0x8186: 3}
    m(s, REQ=True, MB_ADDR=1, MODE=7, DATA_ADDR=40001, DATA_LEN=1, DATA_PTR="%MW320")
    assert m.by_status == {0x8186: 3, 0x8188: 1}


class Answering(NullLink):
    """Answers each request at the next poll with `values` (a read) or nothing (a write)."""

    def __init__(self, values=()) -> None:
        super().__init__()
        self.values, self.requests = list(values), []

    def submit(self, req, now_ns: int) -> None:
        super().submit(req, now_ns)
        self.requests.append(req)

    def poll(self, now_ns: int):
        return {"status": 0, "values": self.values, "attempts": 1} if self.requests else None


def call(m, s, **pins):
    base = dict(REQ=True, MB_ADDR=1, MODE=0, DATA_ADDR=40001, DATA_LEN=1, DATA_PTR="%MW320")
    return m(s, **{**base, **pins})


def test_master_starts_idle_and_counts_each_request_once():
    link = Answering([7])
    m = Modbus_Master(Port(link))
    assert (m.DONE, m.ERROR, m.BUSY, m.requests) == (False, False, False, 0)
    s = Scan()
    for _ in range(6):  # REQ held TRUE: one request, not one per scan
        call(m, s)
    assert m.requests == 1 and len(link.requests) == 1 and s["%MW320"] == 7
    call(m, s, REQ=False)
    call(m, s)
    assert m.requests == 2


def test_station_247_is_the_last_valid_one():
    m = Modbus_Master(Port(Answering([1])))
    call(m, Scan(), MB_ADDR=247)
    assert not m.ERROR and m.BUSY
    m = Modbus_Master(Port(Answering([1])))
    call(m, Scan(), MB_ADDR=248)
    assert m.ERROR and m.STATUS == 0x8186


def test_a_data_ptr_that_is_no_address_is_refused():
    m = Modbus_Master(Port(Answering([1])))
    call(m, Scan(), DATA_PTR="%XYZ")
    assert m.ERROR and m.STATUS == 0x818C and not m.BUSY


@pytest.mark.parametrize("ptr,expect", [
    ("%M0.7", ["%M0.7", "%M1.0", "%M1.1"]),
    ("%DB5.DBX2.6", ["%DB5.DBX2.6", "%DB5.DBX2.7", "%DB5.DBX3.0"]),
])
def test_coils_land_on_consecutive_bits_across_bytes(ptr, expect):
    m = Modbus_Master(Port(Answering([1, 0, 1])))
    s = Scan()
    call(m, s, DATA_ADDR=1, DATA_LEN=3, DATA_PTR=ptr)
    call(m, s)
    assert m.DONE and {k: s.mem[k] for k in expect} == dict(zip(expect, [1, 0, 1]))


@pytest.mark.parametrize("mode,addr,length,ok", [
    (0, 9999, 1, True), (0, 9999, 2, False), (0, 10000, 1, False),            # coils end at 9999
    (0, 19999, 1, True), (0, 19999, 2, False), (0, 20000, 1, False),          # inputs end at 19999
    (0, 39999, 1, True), (0, 39999, 2, False), (0, 40000, 1, False),          # input registers
    (0, 49999, 1, True), (0, 49999, 2, False), (0, 50000, 1, False),          # holding registers
    (0, 465535, 1, True), (0, 465535, 2, False), (0, 465536, 1, False),       # extended holding
    (0, 1, 2000, True), (0, 1, 2001, False), (2, 1, 1968, True), (2, 1, 1969, False),   # coil lengths
])
def test_data_addr_and_length_limits_of_the_s7_manual(mode, addr, length, ok):
    from plc.modbus import map_request

    got = map_request(mode, addr, length)
    assert (not isinstance(got, int)) == ok, got
    if not ok:
        assert got in (0x8189, 0x818A)


def test_inputs_are_bits_and_input_registers_words():
    from plc.modbus import map_request

    assert map_request(0, 10001, 1).bits and not map_request(0, 30001, 1).bits
    m = Modbus_Master(Port(Answering([1])))
    call(m, Scan(), DATA_ADDR=10001, DATA_PTR="%MW320")  # a word pointer for bits
    assert m.ERROR and m.STATUS == 0x818C


def test_master_status_starts_at_zero():
    m = Modbus_Master(Port())
    assert m.STATUS == 0 and m.by_status == {}
