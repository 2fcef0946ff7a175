"""`Modbus_Comm_Load` and `Modbus_Master`, as the S7-1200 runs them.

A `Port` is one serial interface (a CM 1241 or the CB): the link that carries
its frames and the one request it may have in flight. `Modbus_Comm_Load`
configures it; `Modbus_Master` issues requests over it. Both are instruction
objects, created once (like their instance DBs) and called every scan.

`Modbus_Master` (SPEC §3):
- a rising edge of REQ starts a request; while BUSY, further edges are ignored;
- MODE 0 read, 1 write, 2 write multiple; DATA_ADDR picks the function code:
  1-9999 coils (FC1 / FC5 / FC15), 10001-19999 inputs (FC2),
  30001-39999 input registers (FC4), 40001-49999 and 400001-465535 holding
  registers (FC3 / FC6 / FC16). MODE 1 with DATA_LEN > 1 uses FC15 / FC16;
- DATA_PTR is an S7 address in M or a DB: a word (``%MW320``, ``%DB2.DBW0``) for
  registers, a bit (``%M400.0``) for coils and inputs; reads land there, writes
  are taken from there when the request starts;
- DONE and ERROR are each TRUE for exactly one call; STATUS is valid with ERROR;
- a parameter error ends the request at once, in the same call
  (16#8186 station, 16#8188 mode, 16#8189 address, 16#818A length, 16#818C DATA_PTR);
- a request on a port that another Master instance is using: 16#8200.

The reply reaches the block through ``s.external(key, poll)``, so a trace
records it and a replay feeds it back without any link.
"""
from __future__ import annotations

from dataclasses import dataclass

from plc.memory import Address, parse_address
from plc.modbus_link import Link, LinkStats, Request
from plc.modbus_status import (
    BAD_BAUD, BAD_DATA_ADDR, BAD_LENGTH, BAD_MODE, BAD_PARITY, BAD_POINTER, BAD_STATION, OK, PORT_BUSY,
)
from plc.errors import AddressError
from plc.rtu_line import S7_PARITY, LineFormat, parse_parity

BAUD_RATES = (300, 600, 1200, 2400, 4800, 9600, 19200, 38400, 57600, 76800, 115200)


class NullLink:
    """A port with nothing behind it: accepts requests, never answers (replay, dry builds)."""

    def __init__(self) -> None:
        self.stats = LinkStats()

    def configure(self, line: LineFormat, retries: int, resp_timeout_ms: int) -> None:
        pass

    def submit(self, req: Request, now_ns: int) -> None:
        self.stats.transactions += 1

    def poll(self, now_ns: int) -> dict | None:
        return None


class Port:
    """One serial interface: its link, and which Master instance holds it."""

    def __init__(self, link: Link | None = None, number: int = 1) -> None:
        self.link = link if link is not None else NullLink()
        self.number = number
        self.owner: object | None = None


class Modbus_Comm_Load:
    """Configure a port: REQ edge, PORT, BAUD, PARITY (0 none, 1 odd, 2 even).

    Instance values as on the CPU: RETRIES (default 2) and RESP_TO [ms] (default 1000).
    """

    def __init__(self, port: Port) -> None:
        self.port = port
        self.RETRIES = 2
        self.RESP_TO = 1000
        self.DONE = False
        self.ERROR = False
        self.STATUS = 0
        self._req = False

    def __call__(self, s, REQ: bool, PORT: int, BAUD: int, PARITY: int) -> "Modbus_Comm_Load":
        self.DONE = self.ERROR = False
        edge, self._req = bool(REQ) and not self._req, bool(REQ)
        if not edge:
            return self
        if BAUD not in BAUD_RATES:
            self.ERROR, self.STATUS = True, BAD_BAUD
        elif PARITY not in S7_PARITY:
            self.ERROR, self.STATUS = True, BAD_PARITY
        else:
            self.port.link.configure(LineFormat(baud=BAUD, parity=parse_parity(int(PARITY))), self.RETRIES, self.RESP_TO)
            self.DONE, self.STATUS = True, OK
        return self


@dataclass(frozen=True)
class Mapping:
    """What a DATA_ADDR and MODE come to on the wire."""

    function: int
    address: int
    """0-based PDU address."""
    bits: bool


def map_request(mode: int, data_addr: int, data_len: int) -> Mapping | int:
    """The function code and PDU address for MODE / DATA_ADDR / DATA_LEN, or a STATUS error word."""
    if mode not in (0, 1, 2):
        return BAD_MODE
    if 1 <= data_addr <= 9999:
        kind, base, last = "coils", 1, 9999
    elif 10001 <= data_addr <= 19999:
        kind, base, last = "inputs", 10001, 19999
    elif 30001 <= data_addr <= 39999:
        kind, base, last = "input_registers", 30001, 39999
    elif 40001 <= data_addr <= 49999:
        kind, base, last = "holding", 40001, 49999
    elif 400001 <= data_addr <= 465535:
        kind, base, last = "holding", 400001, 465535
    else:
        return BAD_DATA_ADDR
    if kind in ("inputs", "input_registers") and mode != 0:
        return BAD_MODE
    bits = kind in ("coils", "inputs")
    if bits:
        max_len = 2000 if mode == 0 else 1968
    else:
        max_len = 125 if mode == 0 else 123
    if not 1 <= data_len <= max_len:
        return BAD_LENGTH
    if data_addr + data_len - 1 > last:
        return BAD_DATA_ADDR
    if mode == 0:
        function = {"coils": 1, "inputs": 2, "input_registers": 4, "holding": 3}[kind]
    elif mode == 1 and data_len == 1:
        function = 5 if bits else 6
    else:
        function = 15 if bits else 16
    return Mapping(function, data_addr - base, bits)


def _elements(ptr: Address, n: int, bits: bool) -> list[str] | int:
    """S7 addresses of the `n` bits or words DATA_PTR covers, or BAD_POINTER."""
    if ptr.area not in ("M", "DB"):
        return BAD_POINTER
    if bits:
        if ptr.width != "X":
            return BAD_POINTER
        first = ptr.byte * 8 + ptr.bit
        return [str(Address(ptr.area, (first + i) // 8, "X", (first + i) % 8, ptr.db)) for i in range(n)]
    if ptr.width != "W":
        return BAD_POINTER
    return [str(Address(ptr.area, ptr.byte + 2 * i, "W", None, ptr.db)) for i in range(n)]


class Modbus_Master:
    """One Modbus_Master instance on a `Port`. Outputs: DONE, BUSY, ERROR, STATUS.

    `requests` counts the requests started and `by_status` their endings
    (program-side statistics; the link keeps the wire-side ones).
    """

    def __init__(self, port: Port, name: str = "Modbus_Master") -> None:
        self.port = port
        self.key = f"modbus:{port.number}:{name}"
        self.DONE = False
        self.BUSY = False
        self.ERROR = False
        self.STATUS = 0
        self.requests = 0
        self.by_status: dict[int, int] = {}
        self._req = False
        self._targets: list[str] | None = None
        """Where the reply of the read in flight goes (None for a write)."""

    def __call__(self, s, REQ: bool, MB_ADDR: int, MODE: int, DATA_ADDR: int, DATA_LEN: int,
                 DATA_PTR: str) -> "Modbus_Master":
        self.DONE = self.ERROR = False
        edge, self._req = bool(REQ) and not self._req, bool(REQ)
        if self.BUSY:
            result = s.external(self.key, self._poll(s.now_ns))
            if result is not None:
                self._complete(s, result)
        elif edge:
            self._start(s, MB_ADDR, MODE, DATA_ADDR, DATA_LEN, DATA_PTR)
        return self

    def _poll(self, now_ns: int):
        link = self.port.link
        return lambda: link.poll(now_ns)

    def _start(self, s, mb_addr: int, mode: int, data_addr: int, data_len: int, data_ptr: str) -> None:
        self.requests += 1
        if not 0 <= mb_addr <= 247:
            return self._fail(BAD_STATION)
        mapping = map_request(mode, data_addr, data_len)
        if isinstance(mapping, int):
            return self._fail(mapping)
        if mb_addr == 0 and mode == 0:
            return self._fail(BAD_STATION)  # a broadcast cannot be read
        try:
            elements = _elements(parse_address(data_ptr), data_len, mapping.bits)
        except AddressError:
            elements = BAD_POINTER
        if isinstance(elements, int):
            return self._fail(elements)
        if self.port.owner is not None and self.port.owner is not self:
            return self._fail(PORT_BUSY)
        values: tuple[int, ...] = ()
        if mode != 0:
            values = tuple(int(s[e]) for e in elements)
        req = Request(mb_addr, mapping.function, mapping.address, data_len, values)
        self.port.owner = self
        self.port.link.submit(req, s.now_ns)
        self._targets = elements if mode == 0 else None
        self.BUSY = True

    def _complete(self, s, result: dict) -> None:
        targets, self._targets = self._targets, None
        self.BUSY = False
        self.port.owner = None
        status = int(result["status"])
        if status == OK:
            for target, value in zip(targets or (), result["values"]):
                s[target] = value
            self.DONE, self.STATUS = True, OK
        else:
            self.ERROR, self.STATUS = True, status
        self.by_status[status] = self.by_status.get(status, 0) + 1

    def _fail(self, status: int) -> None:
        self.ERROR, self.STATUS = True, status
        self.by_status[status] = self.by_status.get(status, 0) + 1
