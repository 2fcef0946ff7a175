"""The RTU slave on a byte stream: frames found by their length or by silence, replies paced to the line.

Receive, two framings (`make_framer`):
- "length" (the default, `LengthFramer`): a request to this slave ends when the
  length its function code (and, for FC15/16, its byte count) announces is in,
  as the master ends a reply; the rest of a frame is waited for up to a frame
  timeout (50 ms) and then dropped as a partial. What cannot be measured by
  length (another id, an unknown function code) ends after t3.5 of silence. Right
  behind a USB serial adapter, which hands bytes over every 1-16 ms.
- "strict" (`FrameAssembler`): a frame ends after t3.5 of silence; an idle gap
  longer than t1.5 between two characters of one frame voids it (MODBUS over Serial
  Line §2.5.1.1). Right for a true UART, whose bytes come as they arrive.

A byte is seen when its stop bit ends, so the idle time before it is its arrival
minus the previous byte's arrival minus one character time. Arrival times are
taken by a reader thread that does nothing else, stamping each read as it
returns, so a frame is closed by the arrival time of its last byte however late
the serving loop gets to it. The OS still schedules that reader: on a loaded
machine a sender's byte can be a fraction of a millisecond late without anything
being wrong on the wire, so in strict framing a gap voids the frame only beyond
t1.5 + `t15_slack_ns` (default 1 ms; 0 is the letter of the standard). Bytes the
OS hands over in one read (a pty's burst, a USB adapter's latency timer) carry
one time stamp: inside such a burst no gap can be seen, and none is guessed.

Transmit: the reply starts no sooner than max(t3.5, turnaround + injected
lateness) after the request's last byte, then goes out one character per
character time, each byte handed over when its stop bit would end, at absolute
deadlines so that scheduling jitter does not add up.
A pseudo-terminal would otherwise move the whole reply in microseconds.

While serving, the drive and its load are stepped in real time every `tick_ns`
(and to the moment of each request before it is answered).

This engine does not use pymodbus's server classes. In 3.16 `broadcast_enable=True`
makes that server silent for broadcasts (and `ignore_missing_devices=True` is meant
to do the same for other ids, though with a `SimDevice` datastore it answers 04),
but its RTU framer hunts byte by byte through anything it cannot parse (so
t1.5/t3.5 cannot be enforced, and an unknown function code is skipped instead of
answered with 01), and it
writes each reply as soon as it is computed, with no hook for the t3.5 wait or
character pacing. The PDUs are `plc.modbus_pdu`'s (`drive_sim.slave`), and the line
(format, t1.5 / t3.5, CRC, `sleep_until`) is `plc.rtu_line`, shared with the PLC's master.
`drive_sim.pymodbus_engine` is the opt-in alternative built on pymodbus's server.
"""
from __future__ import annotations

import heapq
import logging
import os
import queue
import select
import threading
import time
from collections import Counter
from typing import NamedTuple

from drive_sim.coupling import DrivePlant
from drive_sim.slave import BROADCAST, RtuSlave, describe
from plc.rtu_line import (MAX_ADU_BYTES, Clock, LineFormat, announced_request_length, request_head_length,
                           sleep_until)

log = logging.getLogger("drive_sim.server")

def write_paced(fd: int, data: bytes, char_ns: int, start_ns: int, clock: Clock) -> int:
    """Write `data` as a UART would: byte i goes out at start_ns + (i+1)·char_ns, when its stop bit ends.

    A byte becomes visible to the far end only once it has fully arrived, so the
    last byte appears exactly when the frame ends on the wire. Returns that moment [ns].
    """
    for i in range(len(data)):
        sleep_until(start_ns + (i + 1) * char_ns, clock)
        write_all(fd, data[i:i + 1])
    return start_ns + len(data) * char_ns


def write_all(fd: int, data: bytes) -> None:
    """Write all of `data` to the non-blocking `fd`, waiting while it is full."""
    view = memoryview(data)
    while view:
        try:
            n = os.write(fd, view)
        except BlockingIOError:
            select.select([], [fd], [], 0.01)
            continue
        view = view[n:]


class Frame(NamedTuple):
    """One delimited frame."""

    data: bytes
    voided: str | None
    """Why it is dropped without reaching the slave: "t15" (an idle gap > t1.5 + slack inside it),
    "too_long" (more than an RTU frame may hold), "partial" (its announced length never came); None: hand it on."""
    end_ns: int
    """Arrival of its last byte: the moment its t3.5 of silence starts."""


FRAMINGS = ("length", "strict")
"""How the receiver delimits requests: `LengthFramer` (default) or `FrameAssembler` (t1.5 / t3.5 on a true UART)."""

FRAME_TIMEOUT_NS = 50_000_000
"""Length framing: how long after the last arrival the rest of a frame is waited for (above FTDI's 16 ms tick)."""


class FrameAssembler:
    """Strict framing by silence: t3.5 ends a frame, an idle gap > t1.5 (+ slack) inside one voids it.

    Time stamps are arrivals: the moment a byte's stop bit has ended. A frame ends
    t3.5 after its last byte arrived, as a t3.5 timer restarted by each receive
    interrupt sees it; bytes stamped later than that start a new frame, even if the
    frame before was only noticed to be over when they came in. Right for a UART
    whose bytes reach us as they arrive; behind a USB adapter, whose latency timer
    cuts frames into chunks 1-16 ms apart, it splits them (`LengthFramer`).
    """

    framing = "strict"

    def __init__(self, line: LineFormat, t15_slack_ns: int = 1_000_000) -> None:
        self.line = line
        self.void_gap_ns = line.t15_ns + t15_slack_ns
        self.buf = bytearray()
        self.last_ns = 0
        self.voided: str | None = None

    def feed(self, data: bytes, arrived_ns: int) -> list[Frame]:
        """Bytes read at once, stamped `arrived_ns`; returns the frame they close, if any.

        A stamp t3.5 or more after the previous one starts a new frame. Inside a
        frame, the idle time before these bytes is checked against t1.5: n bytes read
        at once took at least (n-1) character times to arrive, so the first of them
        arrived no later than arrived - (n-1)·char, and the idle time before it is at
        most that, minus the previous arrival, minus its own character time. A
        reader that woke late must not blame the line for its own delay.
        """
        closed = []
        if self.buf and arrived_ns - self.last_ns >= self.line.t35_ns:
            closed.append(self._close())
        idle = arrived_ns - len(data) * self.line.char_ns - self.last_ns
        if self.buf and idle > self.void_gap_ns:
            self.voided = self.voided or "t15"
        self.buf += data
        self.last_ns = arrived_ns
        if len(self.buf) > MAX_ADU_BYTES:
            self.voided = "too_long"
        return closed

    def deadline(self) -> int | None:
        """When the frame in progress ends if nothing more arrives [ns]."""
        return self.last_ns + self.line.t35_ns if self.buf else None

    def poll(self, now_ns: int) -> Frame | None:
        """The frame in progress once t3.5 of silence has passed by `now_ns`, else None."""
        if not self.buf or now_ns - self.last_ns < self.line.t35_ns:
            return None
        return self._close()

    def _close(self) -> Frame:
        out = Frame(bytes(self.buf), self.voided, self.last_ns)
        self.buf, self.voided = bytearray(), None
        return out


class LengthFramer:
    """Length framing: a request ends when the length its head announces is in, as a master ends a reply.

    For a line behind a USB adapter, which hands bytes over in chunks every 1-16 ms
    (its latency timer), so gaps inside a frame exceed t1.5 and even t3.5. A frame
    that starts with this slave's id (or 0, a broadcast) and a function code whose
    request length `plc.rtu_line.announced_request_length` knows is closed by its
    length, whatever the gaps in it; bytes after it start the next frame. Its rest is
    waited for up to `frame_timeout_ns` after the last arrival (at least t3.5); then it
    is dropped as a partial, so a truncated frame is not held for ever. Frames whose
    length cannot be known (another id, an unknown function code, an announced length
    over 256 bytes) end after t3.5 of silence, as in strict framing, and go to the
    slave, which stays silent or answers 01. No t1.5 check: gaps here are the adapter's.

    A frame cut short and followed by the next request within `frame_timeout_ns`
    swallows the head of that request and fails its CRC; frames are in step again once
    the line has been quiet for `frame_timeout_ns`, as it is while a master waits for
    a reply that does not come.
    """

    framing = "length"

    def __init__(self, line: LineFormat, slave_id: int | None, frame_timeout_ns: int = FRAME_TIMEOUT_NS) -> None:
        """`slave_id` None: measure requests to any id (a slave behind a wrapper that does not say its id)."""
        self.line, self.ids = line, None if slave_id is None else (slave_id, BROADCAST)
        self.frame_timeout_ns = max(line.t35_ns, frame_timeout_ns)
        self.buf = bytearray()
        self.last_ns = 0

    def _awaited(self) -> bool:
        """Whether the frame in progress may still be a request to this slave whose length is not yet in."""
        buf = self.buf
        if not buf or not self._ours(buf[0]):
            return False
        if len(buf) < 2:
            return True
        if (head := request_head_length(buf[1])) is None:
            return False
        return len(buf) < head or len(buf) < announced_request_length(buf) <= MAX_ADU_BYTES

    def _ours(self, sid: int) -> bool:
        return self.ids is None or sid in self.ids

    def _silence_ns(self) -> int:
        return self.frame_timeout_ns if self._awaited() else self.line.t35_ns

    def feed(self, data: bytes, arrived_ns: int) -> list[Frame]:
        """Bytes read at once, stamped `arrived_ns`; returns the frames they close, in order.

        A stamp later than the frame in progress may wait (t3.5, or `frame_timeout_ns`
        while its length is awaited) closes that frame first; then every frame whose
        announced length is in is cut off the front of the buffer.
        """
        closed = []
        if self.buf and arrived_ns - self.last_ns >= self._silence_ns():
            closed.append(self._close())
        self.buf += data
        self.last_ns = arrived_ns
        while self.buf and self._ours(self.buf[0]) and (n := announced_request_length(self.buf)) is not None \
                and n <= min(len(self.buf), MAX_ADU_BYTES):
            closed.append(Frame(bytes(self.buf[:n]), None, arrived_ns))
            del self.buf[:n]
        return closed

    def deadline(self) -> int | None:
        """When the frame in progress ends if nothing more arrives [ns]."""
        return self.last_ns + self._silence_ns() if self.buf else None

    def poll(self, now_ns: int) -> Frame | None:
        """The frame in progress once it has waited long enough by `now_ns`, else None."""
        if not self.buf or now_ns - self.last_ns < self._silence_ns():
            return None
        return self._close()

    def _close(self) -> Frame:
        why = "partial" if self._awaited() else "too_long" if len(self.buf) > MAX_ADU_BYTES else None
        out = Frame(bytes(self.buf), why, self.last_ns)
        self.buf = bytearray()
        return out


VOID_REASONS = {"t15": "gap > t1.5 inside the frame", "too_long": "longer than 256 bytes",
                "partial": "its announced length did not come within the frame timeout"}


def make_framer(framing: str, line: LineFormat, slave_id: int | None, t15_slack_ns: int = 1_000_000,
                frame_timeout_ns: int = FRAME_TIMEOUT_NS) -> FrameAssembler | LengthFramer:
    """The receiver for `framing` ("length" or "strict"); each takes only its own setting."""
    if framing == "length":
        return LengthFramer(line, slave_id, frame_timeout_ns)
    if framing == "strict":
        return FrameAssembler(line, t15_slack_ns)
    raise ValueError(f"framing must be one of {', '.join(FRAMINGS)}, got {framing!r}")


class ByteReader:
    """Reads `fd` in a thread of its own and stamps each read with its arrival time.

    The serving loop sleeps through reply pacing and model ticks; this thread only
    waits on the line, so a byte's stamp is late by the OS's wake-up time alone.
    `chunks` holds (arrived_ns, data); None once the line is gone.
    """

    def __init__(self, fd: int, clock: Clock, stop: threading.Event) -> None:
        self.fd, self.clock, self.stop = fd, clock, stop
        # queue.Queue, not SimpleQueue: CPython 3.11's SimpleQueue.get(timeout) waits for ever once a
        # signal handler outlasts the timeout (the deadline is recomputed negative), so SIGINT hung the server
        self.chunks: queue.Queue[tuple[int, bytes] | None] = queue.Queue()
        self.thread = threading.Thread(target=self._run, name="rtu-rx", daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while not self.stop.is_set():
            try:
                if not select.select([self.fd], [], [], 0.1)[0]:
                    continue
                data = os.read(self.fd, MAX_ADU_BYTES)
            except (BlockingIOError, InterruptedError):
                continue
            except (OSError, ValueError):  # the line is gone (pty closed, adapter unplugged)
                data = b""
            if not data:  # end of stream: the TCP peer hung up
                self.chunks.put(None)
                return
            self.chunks.put((self.clock(), data))


class ModelTicker:
    """Steps the drive and its load in real time: every `tick_ns`, and to the moment of each request.

    After a stall (a long reply, a busy machine) the next tick is one `tick_ns` from
    now: the model catches up in one `advance_to`, not in a burst of ticks.
    """

    def __init__(self, model: DrivePlant | None, clock: Clock, tick_ns: int = 10_000_000) -> None:
        self.model, self.clock, self.tick_ns = model, clock, tick_ns
        self.next_ns = clock()

    def poll(self) -> None:
        """Step the model if its tick is due."""
        if self.model is not None and (now := self.clock()) >= self.next_ns:
            self.model.advance_to(now)
            self.next_ns += self.tick_ns
            if self.next_ns < self.clock():
                self.next_ns = self.clock() + self.tick_ns

    def advance_to(self, t_ns: int) -> None:
        """Bring the model to `t_ns` (a request's moment) unless it is already past it."""
        if self.model is not None:
            self.model.advance_to(max(t_ns, self.model.t_ns))


class RtuServer:
    """Serves `slave` on the file descriptor `fd` (pty master, serial port or TCP socket)."""

    def __init__(
        self,
        fd: int,
        slave: RtuSlave,
        line: LineFormat = LineFormat(),
        model: DrivePlant | None = None,
        *,
        clock: Clock = time.monotonic_ns,
        tick_ns: int = 10_000_000,
        framing: str = "length",
        t15_slack_ns: int = 1_000_000,
        frame_timeout_ns: int = FRAME_TIMEOUT_NS,
        verbose: bool = False,
    ) -> None:
        self.fd, self.slave, self.line, self.model = fd, slave, line, model
        self.clock, self.tick_ns, self.verbose = clock, tick_ns, verbose
        self.ticker = ModelTicker(model, clock, tick_ns)
        # wrappers of the slave (job.serial_line.SerialLine, test doubles) need not say its id: then any id is measured
        self.assembler = make_framer(framing, line, getattr(slave, "slave_id", None), t15_slack_ns, frame_timeout_ns)
        self.stats: Counter[str] = Counter()
        self.cpu_ns = 0
        """Process CPU time spent from each frame's end to its reply's last byte."""
        self._pending: list[tuple[int, int, bytes, bytes]] = []  # (start_ns, seq, reply, request)
        self._seq = 0

    def serve(self, stop: threading.Event | None = None) -> None:
        """Serve until `stop` is set or the peer hangs up (socket closed)."""
        stop = stop or threading.Event()
        rx = self.assembler
        done = threading.Event()
        reader = ByteReader(self.fd, self.clock, done)
        try:
            while not stop.is_set():
                deadlines = [self.ticker.next_ns] + [d for d in (rx.deadline(),) if d is not None]
                if self._pending:
                    deadlines.append(self._pending[0][0])
                timeout = max(0, min(deadlines) - self.clock()) / 1e9
                try:
                    chunk = reader.chunks.get(timeout=min(timeout, 0.1))
                except queue.Empty:
                    chunk = ()
                # Everything that arrived before `now` is fed before the frame in progress may be closed at `now`.
                now = self.clock()
                while chunk != ():
                    if chunk is None:
                        return
                    for closed in rx.feed(chunk[1], chunk[0]):
                        self._on_frame(closed)
                    try:
                        chunk = reader.chunks.get_nowait()
                    except queue.Empty:
                        chunk = ()
                if (closed := rx.poll(now)) is not None:
                    self._on_frame(closed)
                if self._pending and self.clock() >= self._pending[0][0]:
                    self._send(*heapq.heappop(self._pending))
                self.ticker.poll()
        finally:
            done.set()
            reader.thread.join(timeout=1)

    def _on_frame(self, closed: Frame) -> None:
        frame, end_ns = closed.data, closed.end_ns
        if closed.voided:
            self.stats[f"voided_{closed.voided}"] += 1
            if self.verbose:
                log.info("rx %s  voided: %s", frame.hex(" "), VOID_REASONS[closed.voided])
            return
        cpu0 = time.process_time_ns()
        self.ticker.advance_to(end_ns)
        reply = self.slave.handle_frame(frame, end_ns)
        self.stats["frames"] += 1
        if self.verbose:
            log.info("rx %s  %s", frame.hex(" "), describe(frame, self.slave.profile))
        if reply is None:
            self.stats["silent"] += 1
            if self.verbose:
                log.info("   (no reply)")
        else:
            start = end_ns + max(self.line.t35_ns, reply.delay_ns)
            self._seq += 1
            heapq.heappush(self._pending, (start, self._seq, reply.frame, frame))
        self.cpu_ns += time.process_time_ns() - cpu0

    def _send(self, start_ns: int, _seq: int, reply: bytes, request: bytes) -> None:
        cpu0 = time.process_time_ns()
        write_paced(self.fd, reply, self.line.char_ns, max(start_ns, self.clock()), self.clock)
        self.stats["replies"] += 1
        self.cpu_ns += time.process_time_ns() - cpu0
        if self.verbose:
            log.info("tx %s  %s", reply.hex(" "), describe(reply, self.slave.profile, request))
