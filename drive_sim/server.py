"""The RTU slave on a byte stream: frames found by silence, replies paced to the line.

Receive: a frame ends after t3.5 of silence; a gap longer than t1.5 between two
characters of one frame voids it (MODBUS over Serial Line §2.5.1.1). Gaps are
measured between the moments bytes reach this process, which the OS schedules:
on a loaded machine a sender's byte can be a fraction of a millisecond late
without anything being wrong on the wire. So a gap voids the frame only beyond
t1.5 + `t15_slack_ns` (default 1 ms; 0 is the letter of the standard). A USB
adapter delivers bytes in bursts (its latency timer), where only t3.5 is usable.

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
but its RTU framer finds frames by their computed length and hunts
byte by byte through anything it cannot parse (so t1.5/t3.5 cannot be enforced,
and an unknown function code is skipped instead of answered with 01), and it
writes each reply as soon as it is computed, with no hook for the t3.5 wait or
character pacing. pymodbus still decodes and encodes every PDU (`drive_sim.slave`).
`drive_sim.pymodbus_engine` is the opt-in alternative built on pymodbus's server.
"""
from __future__ import annotations

import heapq
import logging
import os
import select
import threading
import time
from collections import Counter
from typing import Callable

from drive_sim.coupling import DrivePlant
from drive_sim.rtu import MAX_ADU_BYTES, LineFormat
from drive_sim.slave import RtuSlave, describe

log = logging.getLogger("drive_sim.server")

Clock = Callable[[], int]


def sleep_until(deadline_ns: int, clock: Clock) -> None:
    """Sleep to an absolute deadline of `clock` [ns]."""
    while (left := deadline_ns - clock()) > 0:
        time.sleep(left / 1e9)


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


class FrameAssembler:
    """Delimits RTU frames by silence: t3.5 ends a frame, a gap > t1.5 (+ slack) inside one voids it."""

    def __init__(self, line: LineFormat, t15_slack_ns: int = 1_000_000) -> None:
        self.line = line
        self.void_gap_ns = line.t15_ns + t15_slack_ns
        self.buf = bytearray()
        self.last_ns = 0
        self.voided = False

    def feed(self, data: bytes, now_ns: int) -> None:
        """Bytes that reached us at `now_ns`.

        n bytes read at once took at least (n-1) character times to arrive, so the
        gap before the first of them is at most (now - last) - (n-1)·char: a reader
        that woke late must not blame the line for its own delay.
        """
        gap = now_ns - self.last_ns - (len(data) - 1) * self.line.char_ns
        if self.buf and gap > self.void_gap_ns:
            self.voided = True
        self.buf += data
        self.last_ns = now_ns
        if len(self.buf) > MAX_ADU_BYTES:
            self.voided = True

    def deadline(self) -> int | None:
        """When the frame in progress ends if nothing more arrives [ns]."""
        return self.last_ns + self.line.t35_ns if self.buf else None

    def poll(self, now_ns: int) -> tuple[bytes, bool] | None:
        """(frame, voided) once t3.5 of silence has passed, else None."""
        if not self.buf or now_ns - self.last_ns < self.line.t35_ns:
            return None
        out = (bytes(self.buf), self.voided)
        self.buf, self.voided = bytearray(), False
        return out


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
        t15_slack_ns: int = 1_000_000,
        verbose: bool = False,
    ) -> None:
        self.fd, self.slave, self.line, self.model = fd, slave, line, model
        self.clock, self.tick_ns, self.verbose = clock, tick_ns, verbose
        self.ticker = ModelTicker(model, clock, tick_ns)
        self.assembler = FrameAssembler(line, t15_slack_ns)
        self.stats: Counter[str] = Counter()
        self.cpu_ns = 0
        """Process CPU time spent from each frame's end to its reply's last byte."""
        self._pending: list[tuple[int, int, bytes, bytes]] = []  # (start_ns, seq, reply, request)
        self._seq = 0

    def serve(self, stop: threading.Event | None = None) -> None:
        """Serve until `stop` is set or the peer hangs up (socket closed)."""
        stop = stop or threading.Event()
        rx = self.assembler
        while not stop.is_set():
            deadlines = [self.ticker.next_ns] + [d for d in (rx.deadline(),) if d is not None]
            if self._pending:
                deadlines.append(self._pending[0][0])
            timeout = max(0, min(deadlines) - self.clock()) / 1e9
            readable, _, _ = select.select([self.fd], [], [], min(timeout, 0.1))
            if readable:
                try:
                    data = os.read(self.fd, MAX_ADU_BYTES)
                except (BlockingIOError, InterruptedError):
                    continue
                except OSError:  # the line is gone (pty closed, adapter unplugged)
                    return
                if not data:  # end of stream: the TCP peer hung up
                    return
                rx.feed(data, self.clock())
            if (done := rx.poll(self.clock())) is not None:
                frame, voided = done
                if voided:
                    self.stats["voided_t15"] += 1
                    if self.verbose:
                        log.info("rx %s  voided: gap > t1.5 inside the frame", frame.hex(" "))
                else:
                    self._on_frame(frame, rx.last_ns)
            if self._pending and self.clock() >= self._pending[0][0]:
                self._send(*heapq.heappop(self._pending))
            self.ticker.poll()

    def _on_frame(self, frame: bytes, end_ns: int) -> None:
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
