"""The wire under `Modbus_Master`: one Modbus RTU transaction at a time.

A link takes a request, carries it to the slave and hands back, in a later scan,
one result: a plain dict ``{"status": int, "values": [...], "attempts": int}``
(status 0 = done, else the S7 STATUS word), so that the scan context can record
it in the trace and a replay can feed it back.

Two links:
- `InProcessLink` carries real RTU frames to a slave's ``handle_frame`` and
  charges each transaction its wire time in *virtual* time:
  request chars + t3.5 + turnaround + reply chars + t3.5.
- `SerialLink` talks to a device or a pty through a pymodbus 3.16 serial client
  in a background thread, in real time; the scan only looks at a queue.

Address base: requests carry the 0-based PDU address; the S7 40001 convention
is `plc.modbus`'s business, never the link's.
"""
from __future__ import annotations

import queue
import threading
from collections import Counter
from dataclasses import dataclass, field
from typing import Callable, Protocol

from pymodbus.framer.rtu import FramerRTU
from pymodbus.pdu import DecodePDU
from pymodbus.pdu.bit_message import (
    ReadCoilsRequest,
    ReadDiscreteInputsRequest,
    WriteMultipleCoilsRequest,
    WriteSingleCoilRequest,
)
from pymodbus.pdu.register_message import (
    ReadHoldingRegistersRequest,
    ReadInputRegistersRequest,
    WriteMultipleRegistersRequest,
    WriteSingleRegisterRequest,
)

# S7-1200 Modbus_Master STATUS words (SPEC §3).
OK = 0x0000
NO_RESPONSE = 0x80C8
PORT_BUSY = 0x8200
CRC_ERROR = 0x8380
EXC_ILLEGAL_FUNCTION = 0x8381  # exception 01
EXC_ILLEGAL_VALUE = 0x8382  # exception 03
EXC_ILLEGAL_ADDRESS = 0x8383  # exception 02
EXC_OTHER = 0x8384  # exception 04 and above
WRONG_FUNCTION = 0x8386
WRONG_SLAVE = 0x8387
ECHO_MISMATCH = 0x8388
BAD_STATION = 0x8186
BAD_MODE = 0x8188
BAD_DATA_ADDR = 0x8189
BAD_LENGTH = 0x818A

_EXCEPTION_STATUS = {1: EXC_ILLEGAL_FUNCTION, 2: EXC_ILLEGAL_ADDRESS, 3: EXC_ILLEGAL_VALUE}


@dataclass(frozen=True)
class LineSettings:
    """Serial character format. RTU: start + 8 data + parity + stop bits."""

    baud: int = 9600
    parity: int = 0
    """0 none, 1 odd, 2 even (the S7 PARITY input)."""
    stop_bits: int = 1
    """The thesis's 'no parity' in practice is 8N1; the standard's 8N2 is `stop_bits=2`."""

    @property
    def char_bits(self) -> int:
        return 1 + 8 + (1 if self.parity else 0) + self.stop_bits

    @property
    def char_ns(self) -> int:
        return self.char_bits * 1_000_000_000 // self.baud

    @property
    def t35_ns(self) -> int:
        """Inter-frame silence: 3.5 characters, fixed at 1.75 ms above 19200 Bd."""
        if self.baud > 19200:
            return 1_750_000
        return 7 * self.char_bits * 1_000_000_000 // (2 * self.baud)

    def transaction_ns(self, request_len: int, reply_len: int, turnaround_ns: int = 0) -> int:
        """Wire time of one transaction [ns]: request + t3.5 + turnaround + reply + t3.5."""
        return (request_len + reply_len) * self.char_ns + 2 * self.t35_ns + turnaround_ns


@dataclass(frozen=True)
class Request:
    """One Modbus transaction, 0-based PDU address."""

    slave: int
    function: int
    address: int
    count: int
    values: tuple[int, ...] = ()
    """Registers (FC6/16) or bits as 0/1 (FC5/15) to write."""


def _pdu(req: Request):
    kw = dict(address=req.address, dev_id=req.slave)
    match req.function:
        case 1:
            return ReadCoilsRequest(count=req.count, **kw)
        case 2:
            return ReadDiscreteInputsRequest(count=req.count, **kw)
        case 3:
            return ReadHoldingRegistersRequest(count=req.count, **kw)
        case 4:
            return ReadInputRegistersRequest(count=req.count, **kw)
        case 5:
            return WriteSingleCoilRequest(bits=[bool(req.values[0])], **kw)
        case 6:
            return WriteSingleRegisterRequest(registers=[req.values[0] & 0xFFFF], **kw)
        case 15:
            return WriteMultipleCoilsRequest(bits=[bool(v) for v in req.values], **kw)
        case 16:
            return WriteMultipleRegistersRequest(registers=[v & 0xFFFF for v in req.values], **kw)
    raise ValueError(f"function code {req.function} is not one Modbus_Master issues")


_FRAMER = FramerRTU(DecodePDU(is_server=False))


def encode_request(req: Request) -> bytes:
    """The request's RTU frame: slave, PDU, CRC-16/MODBUS (low byte first)."""
    return _FRAMER.buildFrame(_pdu(req))


def crc16(data: bytes) -> int:
    """CRC-16/MODBUS as transmitted (the two bytes read big-endian, i.e. low byte first on the wire)."""
    return FramerRTU.compute_CRC(data)


def reply_length(req: Request) -> int:
    """Bytes of the normal reply frame to `req`."""
    if req.function in (1, 2):
        return 5 + (req.count + 7) // 8
    if req.function in (3, 4):
        return 5 + 2 * req.count
    return 8


def decode_reply(req: Request, frame: bytes) -> dict:
    """Check a reply frame against its request; return the result dict."""
    if len(frame) < 5 or crc16(frame[:-2]) != int.from_bytes(frame[-2:], "big"):
        return {"status": CRC_ERROR, "values": []}
    if frame[0] != req.slave:
        return {"status": WRONG_SLAVE, "values": []}
    fc = frame[1]
    if fc == req.function | 0x80:
        return {"status": _EXCEPTION_STATUS.get(frame[2], EXC_OTHER), "values": []}
    if fc != req.function:
        return {"status": WRONG_FUNCTION, "values": []}
    pdu = DecodePDU(is_server=False).decode(frame[1:-2])
    if pdu is None:
        return {"status": WRONG_FUNCTION, "values": []}
    if req.function in (1, 2):
        return {"status": OK, "values": [int(b) for b in pdu.bits[: req.count]]}
    if req.function in (3, 4):
        if len(pdu.registers) != req.count:
            return {"status": ECHO_MISMATCH, "values": []}
        return {"status": OK, "values": list(pdu.registers)}
    # Writes echo what they wrote (FC5/6) or address and count (FC15/16).
    echo_ok = {
        5: lambda: pdu.address == req.address and bool(pdu.bits[0]) == bool(req.values[0]),
        6: lambda: pdu.address == req.address and pdu.registers[0] == req.values[0] & 0xFFFF,
        15: lambda: pdu.address == req.address and pdu.count == req.count,
        16: lambda: pdu.address == req.address and pdu.count == req.count,
    }[req.function]()
    return {"status": OK if echo_ok else ECHO_MISMATCH, "values": []}


@dataclass
class LinkStats:
    """What went over the wire, for the main job's summary."""

    transactions: int = 0
    attempts: int = 0
    broadcasts: int = 0
    wire_ns: int = 0
    by_status: Counter = field(default_factory=Counter)

    def as_dict(self) -> dict:
        return {
            "transactions": self.transactions,
            "attempts": self.attempts,
            "retries": self.attempts - self.transactions,
            "broadcasts": self.broadcasts,
            "wire_time_s": self.wire_ns / 1e9,
            "by_status": {f"16#{k:04X}": v for k, v in sorted(self.by_status.items())},
        }


class Link(Protocol):
    """What `Modbus_Comm_Load` and `Modbus_Master` need of a port."""

    stats: LinkStats

    def configure(self, line: LineSettings, retries: int, resp_timeout_ms: int) -> None: ...

    def submit(self, req: Request, now_ns: int) -> None: ...

    def poll(self, now_ns: int) -> dict | None: ...


class SlaveHandler(Protocol):
    def __call__(self, frame: bytes, now_ns: int): ...


class InProcessLink:
    """RTU frames to an in-process slave, timed on the virtual clock.

    `handle_frame(frame, now_ns)` answers with an object carrying `.frame` and
    `.delay_ns` (turnaround), or None for silence (drive_sim's RtuSlave).
    Setting `offline` cuts the cable: every attempt meets silence.
    `tamper`, if set, may rewrite a reply frame (tests inject CRC and slave errors).
    """

    def __init__(self, handle_frame: SlaveHandler, line: LineSettings | None = None,
                 retries: int = 2, resp_timeout_ms: int = 1000):
        self._handle = handle_frame
        self.line = line or LineSettings()
        self.retries = retries
        self.resp_timeout_ns = resp_timeout_ms * 1_000_000
        self.offline = False
        self.tamper: Callable[[bytes], bytes] | None = None
        self.stats = LinkStats()
        self._req: Request | None = None
        self._frame = b""
        self._attempt = 0
        self._arrives_ns = 0
        self._done_ns: int | None = None
        self._result: dict | None = None

    def configure(self, line: LineSettings, retries: int, resp_timeout_ms: int) -> None:
        self.line, self.retries, self.resp_timeout_ns = line, retries, resp_timeout_ms * 1_000_000

    @property
    def busy(self) -> bool:
        return self._req is not None

    def submit(self, req: Request, now_ns: int) -> None:
        if self._req is not None:
            raise RuntimeError("one request at a time per port")
        self._req, self._frame, self._attempt = req, encode_request(req), 0
        self.stats.transactions += 1
        self._send(now_ns)

    def _send(self, start_ns: int) -> None:
        self._attempt += 1
        self.stats.attempts += 1
        self._arrives_ns = start_ns + len(self._frame) * self.line.char_ns
        self._done_ns, self._result = None, None

    def poll(self, now_ns: int) -> dict | None:
        req = self._req
        if req is None:
            return None
        if self._done_ns is None and now_ns >= self._arrives_ns:
            self._deliver()
        if self._done_ns is not None and now_ns >= self._done_ns:
            return self._finish(self._result)
        if self._done_ns is None and now_ns >= self._arrives_ns + self.resp_timeout_ns:
            if self._attempt <= self.retries:
                self._send(self._arrives_ns + self.resp_timeout_ns)
                return self.poll(now_ns)
            return self._finish({"status": NO_RESPONSE, "values": []})
        return None

    def _deliver(self) -> None:
        """The request's last character has arrived: the slave answers (or not)."""
        req, t = self._req, self._arrives_ns
        reply = None if self.offline else self._handle(self._frame, t)
        if req.slave == 0:
            # Broadcast: nobody answers; the master waits t3.5 and is done.
            self.stats.broadcasts += 1
            self._done_ns, self._result = t + self.line.t35_ns, {"status": OK, "values": []}
            return
        if reply is None:
            return
        frame = self.tamper(reply.frame) if self.tamper else reply.frame
        self._done_ns = t + 2 * self.line.t35_ns + reply.delay_ns + len(frame) * self.line.char_ns
        self._result = decode_reply(req, frame)

    def _finish(self, result: dict) -> dict:
        result = {**result, "attempts": self._attempt}
        self.stats.by_status[result["status"]] += 1
        self.stats.wire_ns += self.line.transaction_ns(len(self._frame), reply_length(self._req))
        self._req = None
        return result


_PARITY = {0: "N", 1: "O", 2: "E"}


class SerialLink:
    """A device or a pty, served by a pymodbus serial client in a worker thread.

    The scan submits and polls; only the worker touches the port, so a scan never
    waits for the wire. pymodbus drops frames with a bad CRC or from another
    slave while it hunts for the reply, so on this link those faults end as
    16#80C8 after the retries (a deviation from the CPU, documented).
    """

    def __init__(self, port: str, line: LineSettings | None = None, retries: int = 2,
                 resp_timeout_ms: int = 1000):
        self.port = port
        self.line = line or LineSettings()
        self.retries = retries
        self.resp_timeout_ms = resp_timeout_ms
        self.stats = LinkStats()
        self._jobs: queue.Queue = queue.Queue()
        self._results: queue.Queue = queue.Queue()
        self._outstanding: Request | None = None
        self._client = None
        self._thread = threading.Thread(target=self._work, name=f"modbus-{port}", daemon=True)
        self._thread.start()

    def configure(self, line: LineSettings, retries: int, resp_timeout_ms: int) -> None:
        self._jobs.put(("configure", (line, retries, resp_timeout_ms)))

    @property
    def busy(self) -> bool:
        return self._outstanding is not None

    def submit(self, req: Request, now_ns: int) -> None:
        if self._outstanding is not None:
            raise RuntimeError("one request at a time per port")
        self._outstanding = req
        self._jobs.put(("request", req))

    def poll(self, now_ns: int) -> dict | None:
        try:
            result = self._results.get_nowait()
        except queue.Empty:
            return None
        req, self._outstanding = self._outstanding, None
        self.stats.transactions += 1
        self.stats.attempts += result["attempts"]
        self.stats.by_status[result["status"]] += 1
        self.stats.wire_ns += self.line.transaction_ns(len(encode_request(req)), reply_length(req))
        return result

    def close(self) -> None:
        self._jobs.put(("close", None))
        self._thread.join(timeout=2)

    def _open(self) -> None:
        from pymodbus.client import ModbusSerialClient

        if self._client is not None:
            self._client.close()
        self._client = ModbusSerialClient(
            self.port, baudrate=self.line.baud, bytesize=8, parity=_PARITY[self.line.parity],
            stopbits=self.line.stop_bits, timeout=self.resp_timeout_ms / 1000, retries=0)
        self._client.connect()

    def _work(self) -> None:
        while True:
            kind, arg = self._jobs.get()
            if kind == "close":
                if self._client is not None:
                    self._client.close()
                return
            if kind == "configure":
                self.line, self.retries, self.resp_timeout_ms = arg
                self._open()
                continue
            if self._client is None:
                self._open()
            self._results.put(self._transact(arg))

    def _transact(self, req: Request) -> dict:
        from pymodbus.exceptions import ModbusException

        result = {"status": NO_RESPONSE, "values": []}
        for attempt in range(1, self.retries + 2):
            try:
                pdu = self._client.execute(req.slave == 0, _pdu(req))
            except ModbusException:
                continue
            if req.slave == 0:
                return {"status": OK, "values": [], "attempts": attempt}
            frame = _FRAMER.buildFrame(pdu)
            result = decode_reply(req, frame)
            return {**result, "attempts": attempt}
        return {**result, "attempts": self.retries + 1}
