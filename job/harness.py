"""The bench under a test harness's control, as S7-PLCSIM Advanced gives a virtual CPU to a test.

`Harness.build(...)` takes `build_session`'s arguments and returns the bench frozen at power-on:
nothing runs until the harness says so. Then:

- `step(n)` scans n cycles; `run_until(condition)` scans until a condition on the tags holds
  (a sync point), `on_cycle_end(h)` called after every cycle; `run_for(seconds)`;
- `read(tag)`, `write(tag, value)` by name (a write is a watch-table modify: it lands at the
  start of the next cycle, on any tag, as the test wants it, HMI access rules or not);
- `resume()` lets the bench scan by itself in a thread, paced at `time_scale` × real time
  (×0.1 … ×100; None: as fast as it goes), and `freeze()` stops it at the end of a cycle;
- `snapshot()` and `restore(snap)`: the whole bench (CPU memory, timers, counters, edges, the
  Modbus transaction in flight, the cable, the emulated drive, the plant, the scripted actions
  still to come, and the trace position). Restoring and scanning on gives, bit for bit, the
  trace the original run gave from that point: virtual time makes the bench deterministic.

The trace is kept in memory (`trace_records`), so a restore can take it back to where it was.
"""
from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from job.session import Session, Wiring, build_session
from plc import snapshot as snap
from plc.trace import TraceWriter

TIME_SCALES = (0.1, 100.0)
"""The range of virtual seconds per real second the harness paces at (as PLCSIM Advanced's)."""

Condition = Callable[["Harness"], bool]


@dataclass(frozen=True)
class BenchSnapshot:
    """The bench's state at one cycle boundary; restore it with `Harness.restore`."""

    state: snap.Snapshot
    trace_position: int
    """How many trace records had been written."""
    scan_count: int
    t_ns: int


class Harness:
    """A session scanned only when the harness says so (see the module docstring)."""

    def __init__(self, session: Session) -> None:
        if session.wiring is not Wiring.EMBEDDED:
            raise ValueError("a harness runs the embedded bench in virtual time (Wiring.EMBEDDED), "
                             f"not {session.wiring.value}")
        writer = session.cpu.trace
        if writer is not None and getattr(writer, "records", None) is None:
            raise ValueError("a harness keeps the trace in memory (trace=TraceWriter(None)) so that "
                             "restore can take it back; a trace on disk cannot be rewound")
        self.session = session
        self._writer = writer
        self._time_scale: float | None = None
        self._lock = threading.RLock()
        self._run_stop = threading.Event()
        self._thread: threading.Thread | None = None

    @classmethod
    def build(cls, program: Any = "demo", *, trace: bool = True, time_scale: float | None = None,
              **kwargs: Any) -> Harness:
        """`build_session(program, **kwargs)` in virtual time with its trace in memory (or none)."""
        session = build_session(program, wiring=Wiring.EMBEDDED, trace=TraceWriter(None) if trace else None,
                                **kwargs)
        harness = cls(session)
        harness.time_scale = time_scale
        return harness

    # -- tags ---------------------------------------------------------------
    @property
    def cpu(self):
        return self.session.cpu

    def read(self, tag: str) -> Any:
        """A tag's (or `%` address's) value as the last cycle left it."""
        return self.session.cpu.read(tag)

    def write(self, tag: str, value: Any) -> None:
        """Write a tag (or `%` address) at the start of the next cycle (checked now)."""
        self.session.cpu.modify(tag, value)

    @property
    def trace_records(self) -> list[dict[str, Any]]:
        """The trace so far (header first); empty when built without one."""
        return self._writer.records if self._writer is not None else []

    @property
    def elapsed_s(self) -> float:
        return self.session.elapsed_s

    # -- stepping -----------------------------------------------------------
    def step(self, n: int = 1, on_cycle_end: Callable[[Harness], None] | None = None) -> int:
        """Scan `n` cycles (fewer if the CPU goes to STOP); how many ran."""
        return self._scan(n, None, on_cycle_end)

    def run_until(self, condition: Condition, max_cycles: int = 1_000_000,
                  on_cycle_end: Callable[[Harness], None] | None = None) -> bool:
        """Scan until `condition(harness)` holds after a cycle (a sync point); False if it did
        not within `max_cycles` or the CPU went to STOP."""
        self._scan(max_cycles, condition, on_cycle_end)
        return bool(condition(self))

    def run_for(self, seconds: float, on_cycle_end: Callable[[Harness], None] | None = None) -> int:
        """Scan for `seconds` of PLC time; how many cycles ran."""
        self.session.start()
        end = self.session.cpu.now_ns + round(seconds * 1e9)
        return self._scan(None, lambda h: h.session.cpu.now_ns >= end, on_cycle_end)

    def _scan(self, n: int | None, condition: Condition | None,
              on_cycle_end: Callable[[Harness], None] | None) -> int:
        if self._thread is not None and threading.current_thread() is not self._thread:
            raise RuntimeError("the bench is running by itself: freeze() it before stepping it")
        session = self.session
        done = 0
        with self._lock:
            session.start()
            paced = self._time_scale is not None
            wall0, virt0 = time.monotonic_ns(), session.cpu.now_ns
            while (n is None or done < n) and session.cpu.mode == "RUN" and not self._run_stop.is_set():
                if condition is not None and condition(self):
                    break
                session.step()
                done += 1
                if on_cycle_end is not None:
                    on_cycle_end(self)
                if paced:   # virtual time runs time_scale times faster than the wall clock
                    due = wall0 + (session.cpu.now_ns - virt0) / self._time_scale
                    delay = (due - time.monotonic_ns()) / 1e9
                    if delay > 0:
                        time.sleep(delay)
        return done

    # -- running by itself --------------------------------------------------
    @property
    def time_scale(self) -> float | None:
        """Virtual seconds per real second while scanning (None: as fast as it goes)."""
        return self._time_scale

    @time_scale.setter
    def time_scale(self, scale: float | None) -> None:
        if scale is not None and not TIME_SCALES[0] <= scale <= TIME_SCALES[1]:
            raise ValueError(f"time_scale {scale!r}: expected {TIME_SCALES[0]:g} to {TIME_SCALES[1]:g} "
                             "(virtual seconds per real second), or None")
        self._time_scale = scale

    @property
    def frozen(self) -> bool:
        return self._thread is None

    def resume(self, on_cycle_end: Callable[[Harness], None] | None = None) -> None:
        """Let the bench scan by itself (paced at `time_scale`) until `freeze()` or STOP."""
        if self._thread is not None:
            return
        self._run_stop.clear()
        self._thread = threading.Thread(target=self._scan, args=(None, None, on_cycle_end),
                                        name="harness-run", daemon=True)
        self._thread.start()

    def freeze(self) -> None:
        """Stop the bench at the end of the cycle it is in; it stays where it is until stepped or resumed."""
        thread = self._thread
        if thread is None:
            return
        self._run_stop.set()
        thread.join()
        self._thread = None
        self._run_stop.clear()

    # -- snapshots ----------------------------------------------------------
    def _skip(self) -> list[Any]:
        """What does not change in a run, or is rewound by position: not recorded."""
        s = self.session
        skip: list[Any] = [s.cpu.tags, s.program, self._lock, self._run_stop, self]
        if self._writer is not None:
            skip.append(self._writer)
        tables = getattr(s.plant, "_tables", None)      # deterministic per speed: shared by every branch
        if tables is not None:
            skip.append(tables)
        return skip

    def snapshot(self) -> BenchSnapshot:
        """The whole bench at this cycle boundary (frozen: a running bench is refused)."""
        if self._thread is not None:
            raise RuntimeError("freeze() the bench before taking a snapshot")
        with self._lock:
            state = snap.take([self.session], skip=self._skip())
            return BenchSnapshot(state, len(self.trace_records), self.session.cpu.scan_count,
                                 self.session.cpu.now_ns)

    def restore(self, snapshot: BenchSnapshot) -> None:
        """Put the bench back where `snapshot` was taken; the trace loses what came after it."""
        if self._thread is not None:
            raise RuntimeError("freeze() the bench before restoring a snapshot")
        with self._lock:
            snap.restore(snapshot.state)
            if self._writer is not None:
                del self._writer.records[snapshot.trace_position:]
