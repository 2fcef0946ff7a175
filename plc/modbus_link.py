"""The wire under `Modbus_Master`: one Modbus RTU transaction at a time.

A link takes a request, carries it to the slave and hands back, in a later scan,
one result: a plain dict ``{"status": int, "values": [...], "attempts": int}``
(status 0 = done, else the S7 STATUS word), so that the scan context can record
it in the trace and a replay can feed it back.

Both links follow `Modbus_Comm_Load`'s RESP_TO and RETRIES the same way:
- an attempt sends the request and waits RESP_TO from its last byte for the first
  byte of a reply; the reply is complete t3.5 after its last byte;
- no reply in time: the attempt has cost RESP_TO, and the next one goes out; after
  RETRIES retries, 16#80C8;
- exception 06 (slave device busy) asks to be asked again later: the next attempt
  goes out when the busy attempt's RESP_TO is over, within the same RETRIES; a slave
  still busy after them gives 16#80C8, like a silent one (a deviation from the CPU,
  which reports 16#8384 at once: docs/runtime.md);
- before each send, whatever has already begun to arrive is dropped (a reply that
  came too late); one arriving during a later wait is taken, as on a real line.

Two links:
- `InProcessLink` carries real RTU frames to a slave's ``handle_frame`` and
  times them on the *virtual* clock, byte by byte as the wire would.
- `SerialLink` talks to a device or a pty in real time from a worker thread, with
  its own RTU line layer on pyserial; the scan only looks at a queue.

The PDUs are `plc.modbus_pdu`'s and the line (character and t3.5 times, CRC,
frame lengths) is `plc.rtu_line`'s, the same code the emulated drive uses; timing
and retries are this module's, on both links, so the two cannot disagree about them.
STATUS words come from `plc.modbus_status`.
Address base: requests carry the 0-based PDU address; the S7 40001 convention
is `plc.modbus`'s business, never the link's.
"""
from __future__ import annotations

import queue
import select
import threading
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Callable, Protocol

from plc import modbus_pdu as pdu
from plc.modbus_status import (  # noqa: F401  (re-exported: the link's STATUS words)
    BAD_DATA_ADDR,
    BAD_LENGTH,
    BAD_MODE,
    BAD_STATION,
    CRC_ERROR,
    ECHO_MISMATCH,
    EXC_ILLEGAL_ADDRESS,
    EXC_ILLEGAL_FUNCTION,
    EXC_ILLEGAL_VALUE,
    EXC_OTHER,
    NO_RESPONSE,
    OK,
    PORT_BUSY,
    SLAVE_REFUSALS,
    WRONG_FUNCTION,
    WRONG_SLAVE,
    s7_hex,
    status_of_exception,
)
from plc.rtu_line import LineFormat, announced_length, crc_ok, sleep_until, with_crc
from plc.rtu_line import reply_length as _reply_length


SLAVE_BUSY = pdu.SERVER_DEVICE_BUSY
"""Exception 06, slave device busy: the master "should retransmit the message later"
(Modbus application protocol V1.1b3 §7)."""


@dataclass(frozen=True)
class Request:
    """One Modbus transaction, 0-based PDU address."""

    slave: int
    function: int
    address: int
    count: int
    values: tuple[int, ...] = ()
    """Registers (FC6/16) or bits as 0/1 (FC5/15) to write."""


def encode_request(req: Request) -> bytes:
    """The request's RTU frame: slave, PDU, CRC-16/MODBUS (low byte first)."""
    if req.function not in pdu.FUNCTIONS:
        raise ValueError(f"function code {req.function} is not one Modbus_Master issues")
    return with_crc(bytes([req.slave]) + pdu.encode_request(req.function, req.address, req.count, req.values))


def reply_length(req: Request) -> int:
    """Bytes of the normal reply frame to `req`."""
    return _reply_length(req.function, req.count)


def decode_reply(req: Request, frame: bytes) -> dict:
    """Check a reply frame against its request; return the result dict."""
    if len(frame) < 5 or not crc_ok(frame):
        return {"status": CRC_ERROR, "values": []}
    if frame[0] != req.slave:
        return {"status": WRONG_SLAVE, "values": []}
    fc = frame[1]
    if fc == req.function | pdu.EXCEPTION_FLAG:
        return {"status": status_of_exception(frame[2]), "values": [], "exception": frame[2]}
    if fc != req.function:
        return {"status": WRONG_FUNCTION, "values": []}
    try:
        reply = pdu.decode_response(frame[1:-2])
    except pdu.PduError:
        return {"status": WRONG_FUNCTION, "values": []}
    if req.function in pdu.BIT_READS:
        if len(reply.values) < req.count:
            return {"status": ECHO_MISMATCH, "values": []}
        return {"status": OK, "values": list(reply.values[: req.count])}
    if req.function in pdu.REGISTER_READS:
        if len(reply.values) != req.count:
            return {"status": ECHO_MISMATCH, "values": []}
        return {"status": OK, "values": list(reply.values)}
    # Writes echo what they wrote (FC5/6) or address and count (FC15/16).
    if req.function == pdu.WRITE_SINGLE_COIL:
        echo = (pdu.COIL_ON if req.values[0] else pdu.COIL_OFF,)
    elif req.function == pdu.WRITE_SINGLE_REGISTER:
        echo = (req.values[0] & 0xFFFF,)
    else:
        echo = ()
    echo_ok = reply.address == req.address and (reply.values == echo if echo else reply.count == req.count)
    return {"status": OK if echo_ok else ECHO_MISMATCH, "values": []}


def retry_later(outcome: dict) -> bool:
    """A reply that asks to be asked again: exception 06, slave device busy."""
    return outcome.get("exception") == SLAVE_BUSY


@dataclass
class LinkStats:
    """What went over the wire, for the main job's summary."""

    transactions: int = 0
    attempts: int = 0
    broadcasts: int = 0
    busy_replies: int = 0
    """Exception 06 replies, each retried later."""
    stray_replies: int = 0
    """Sends that found a reply waiting which came after its request had given up (dropped)."""
    wire_ns: int = 0
    by_status: Counter = field(default_factory=Counter)

    def as_dict(self) -> dict:
        return {
            "transactions": self.transactions,
            "attempts": self.attempts,
            "retries": self.attempts - self.transactions,
            "broadcasts": self.broadcasts,
            "busy_replies": self.busy_replies,
            "stray_replies": self.stray_replies,
            "wire_time_s": self.wire_ns / 1e9,
            "by_status": {s7_hex(k): v for k, v in sorted(self.by_status.items())},
        }


class Link(Protocol):
    """What `Modbus_Comm_Load` and `Modbus_Master` need of a port."""

    stats: LinkStats

    def configure(self, line: LineFormat, retries: int, resp_timeout_ms: int) -> None: ...

    def submit(self, req: Request, now_ns: int) -> None: ...

    def poll(self, now_ns: int) -> dict | None: ...


class SlaveHandler(Protocol):
    def __call__(self, frame: bytes, now_ns: int): ...


@dataclass(frozen=True)
class _OnLine:
    """A reply on its way: when its first bit leaves the slave, and its bytes."""

    start_ns: int
    frame: bytes


class InProcessLink:
    """RTU frames to an in-process slave, timed on the virtual clock as the wire would time them.

    `handle_frame(frame, now_ns)` answers with an object carrying `.frame` and
    `.delay_ns` (turnaround + lateness), or None for silence (drive_sim's RtuSlave).
    It is called once per attempt, when the request's last byte has arrived; the
    reply starts max(t3.5, delay) later, as `drive_sim.server` sends it, and goes
    out at character time. RESP_TO and RETRIES as in the module docstring.
    Setting `offline` cuts the cable: nothing gets through either way.
    `tamper`, if set, may rewrite a reply frame (tests inject CRC and slave errors).
    """

    def __init__(self, handle_frame: SlaveHandler, line: LineFormat | None = None,
                 retries: int = 2, resp_timeout_ms: int = 1000):
        self._handle = handle_frame
        self.line = line or LineFormat()
        self.retries = retries
        self.resp_timeout_ns = resp_timeout_ms * 1_000_000
        self.offline = False
        self.tamper: Callable[[bytes], bytes] | None = None
        self.stats = LinkStats()
        self._req: Request | None = None
        self._frame = b""
        self._attempt = 0
        self._end_ns = 0
        """When the request's last byte has arrived at the slave."""
        self._delivered = False
        self._line: list[_OnLine] = []
        """Replies sent and not yet taken, in order of their start."""

    def configure(self, line: LineFormat, retries: int, resp_timeout_ms: int) -> None:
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
        # What has begun to arrive before the send is dropped with the receive buffer.
        kept = [r for r in self._line if r.start_ns + self.line.char_ns > start_ns]
        self.stats.stray_replies += len(kept) < len(self._line)
        self._line = kept
        self._end_ns = start_ns + len(self._frame) * self.line.char_ns
        self._delivered = False

    def poll(self, now_ns: int) -> dict | None:
        char, t35 = self.line.char_ns, self.line.t35_ns
        while (req := self._req) is not None:
            if not self._delivered:
                if now_ns < self._end_ns:
                    return None
                self._deliver()
            if req.slave == 0:  # broadcast: nobody answers; the master waits t3.5 and is done
                if now_ns < self._end_ns + t35:
                    return None
                self.stats.broadcasts += 1
                return self._finish({"status": OK, "values": []})
            give_up_ns = self._end_ns + self.resp_timeout_ns
            reply = self._line[0] if self._line else None
            if reply is None or reply.start_ns + char > give_up_ns:
                if now_ns < give_up_ns:
                    return None
                retry_ns = give_up_ns  # silence: the attempt has cost RESP_TO
            else:
                complete_ns = reply.start_ns + len(reply.frame) * char + t35
                if now_ns < complete_ns:
                    return None
                self._line.pop(0)
                outcome = decode_reply(req, reply.frame)
                if not retry_later(outcome):
                    return self._finish(outcome)
                self.stats.busy_replies += 1
                retry_ns = max(give_up_ns, complete_ns)
            if self._attempt > self.retries:
                return self._finish({"status": NO_RESPONSE, "values": []})
            self._send(retry_ns)
        return None

    def _deliver(self) -> None:
        """The request's last character has arrived: the slave answers (or not)."""
        self._delivered = True
        if self.offline:
            self._line.clear()
            return
        reply = self._handle(self._frame, self._end_ns)
        if reply is None or self._req.slave == 0:
            return
        frame = self.tamper(reply.frame) if self.tamper else reply.frame
        start = self._end_ns + max(self.line.t35_ns, reply.delay_ns)
        self._line.append(_OnLine(start, frame))
        self._line.sort(key=lambda r: r.start_ns)

    def _finish(self, outcome: dict) -> dict:
        result = {"status": outcome["status"], "values": outcome["values"], "attempts": self._attempt}
        self.stats.by_status[result["status"]] += 1
        self.stats.wire_ns += self.line.transaction_ns(len(self._frame), reply_length(self._req))
        self._req = None
        return result


class SerialLink:
    """A device or a pty (or ``socket://host:port``), in real time, from a worker thread.

    The scan submits and polls; only the worker touches the port, so a scan never
    waits for the wire. The worker is an RTU master on pyserial: it sends the
    request, waits RESP_TO for the first byte of a reply, reads until t3.5 of
    silence and checks what came with `decode_reply`, as `InProcessLink` does, so a
    bad CRC or another slave's reply ends as 16#8380 / 16#8387 here too.
    """

    def __init__(self, port: str, line: LineFormat | None = None, retries: int = 2,
                 resp_timeout_ms: int = 1000, clock: Callable[[], int] = time.monotonic_ns):
        self.port = port
        self.line = line or LineFormat()
        self.retries = retries
        self.resp_timeout_ns = resp_timeout_ms * 1_000_000
        self.clock = clock
        self.stats = LinkStats()
        self._jobs: queue.Queue = queue.Queue()
        self._results: queue.Queue = queue.Queue()
        self._outstanding: Request | None = None
        self._serial = None
        try:
            self._open()  # here, so that a wrong path is an error at start and not a silent thread
        except OSError as exc:
            raise ValueError(f"serial port {port!r}: {exc.strerror or exc}") from None
        self._thread = threading.Thread(target=self._work, name=f"modbus-{port}", daemon=True)
        self._thread.start()

    def configure(self, line: LineFormat, retries: int, resp_timeout_ms: int) -> None:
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
            result, busy, stray = self._results.get_nowait()
        except queue.Empty:
            return None
        req, self._outstanding = self._outstanding, None
        self.stats.transactions += 1
        self.stats.attempts += result["attempts"]
        self.stats.busy_replies += busy
        self.stats.stray_replies += stray
        self.stats.broadcasts += req.slave == 0
        self.stats.by_status[result["status"]] += 1
        self.stats.wire_ns += self.line.transaction_ns(len(encode_request(req)), reply_length(req))
        return result

    def close(self) -> None:
        self._jobs.put(("close", None))
        self._thread.join(timeout=2)

    def _open(self) -> None:
        import serial

        if self._serial is not None:
            self._serial.close()
            self._serial = None
        self._serial = serial.serial_for_url(self.port, **self.line.serial_kwargs(), timeout=0, exclusive=True)

    def _work(self) -> None:
        while True:
            kind, arg = self._jobs.get()
            if kind == "close":
                if self._serial is not None:
                    self._serial.close()
                return
            try:
                if kind == "configure":
                    self.line, self.retries, timeout_ms = arg
                    self.resp_timeout_ns = timeout_ms * 1_000_000
                    self._open()
                    continue
                if self._serial is None:
                    self._open()
                self._results.put(self._transact(arg))
            except OSError:  # the port is gone (adapter unplugged): a cut cable, and a fresh open next time
                self._serial = None
                if kind == "request":
                    time.sleep((self.retries + 1) * self.resp_timeout_ns / 1e9)
                    self._results.put(({"status": NO_RESPONSE, "values": [], "attempts": self.retries + 1}, 0, 0))

    def _transact(self, req: Request) -> tuple[dict, int, int]:
        """One transaction with its retries: (result, busy replies, sends that found a stray reply)."""
        frame, busy, stray = encode_request(req), 0, 0
        for attempt in range(1, self.retries + 2):
            stray += self._drain()
            end_ns = self.clock() + len(frame) * self.line.char_ns
            self._serial.write(frame)
            if req.slave == 0:  # broadcast: nobody answers; wait t3.5 and done
                sleep_until(end_ns + self.line.t35_ns, self.clock)
                return {"status": OK, "values": [], "attempts": attempt}, busy, stray
            give_up_ns = end_ns + self.resp_timeout_ns
            reply = self._receive(give_up_ns)
            if reply is None:
                continue
            outcome = decode_reply(req, reply)
            if not retry_later(outcome):
                return {"status": outcome["status"], "values": outcome["values"], "attempts": attempt}, busy, stray
            busy += 1
            if attempt <= self.retries:
                sleep_until(give_up_ns, self.clock)
        return {"status": NO_RESPONSE, "values": [], "attempts": self.retries + 1}, busy, stray

    def _drain(self) -> int:
        """Drop what has arrived since the last transaction (a reply that came too late): 1 if anything."""
        waiting = self._serial.in_waiting
        if waiting:
            self._serial.read(waiting)
        return int(waiting > 0)

    def _receive(self, give_up_ns: int) -> bytes | None:
        """The reply: its first byte by `give_up_ns`, then bytes until t3.5 of silence; None if none came.

        The silence is timed by this thread, which the OS and the other threads of the
        process delay, so a gap of t3.5 ends the frame only once it has the length its
        header announces; a shorter one is waited for until RESP_TO is over.
        """
        fd, buf, last_ns = self._serial.fileno(), bytearray(), 0
        while True:
            if not buf:
                limit = give_up_ns
            elif _has_announced_length(buf):
                limit = last_ns + self.line.t35_ns
            else:
                limit = max(give_up_ns, last_ns + self.line.t35_ns)
            if (left := limit - self.clock()) <= 0:
                return bytes(buf) if buf else None
            if select.select([fd], [], [], left / 1e9)[0]:
                data = self._serial.read(self._serial.in_waiting or 1)
                if data:
                    buf += data
                    last_ns = self.clock()


def _has_announced_length(head: bytes) -> bool:
    """Whether a reply starting with `head` is as long as its header says (unknown function code: any length)."""
    if len(head) < 3:
        return False
    need = announced_length(head)
    return need is None or len(head) >= need
