"""The scan executor: STARTUP, then RUN cycles in S7-1200 order.

One RUN cycle, in this order and no other:

1. write the output image to the I/O driver (what the previous cycle left, forces included);
2. read the input image from the I/O driver;
3. apply queued HMI/communication writes, then modifies (one-off), then forced inputs;
   set the system memory byte and the clock memory byte;
4. run the cyclic networks in order;
5. apply forced outputs;
6. housekeeping: cycle monitoring (OB80 on an overrun, STOP on a second overrun in
   one cycle), write the trace record, call the cycle-end hooks (the communication
   doors copy the image they serve there), pad to the minimum cycle time.

STARTUP prepares the cyclic networks (a ladder network compiles its rungs), then
clears the input and output images and the non-retentive memory (tags with
``retain: true`` keep their bytes) and runs the startup block (OB100). The CPU's
time starts after the preparation, so no cycle is charged for it. STOP sets the
outputs to their safe values and writes them to the driver at once.
"""
from __future__ import annotations

from io import IOBase
import math
from collections import deque
from pathlib import Path
from typing import Any, Callable

from plc.config import CPUConfig
from plc.context import ScanContext, TracingContext
from plc.errors import AccessError, PLCError, ProgramError, RangeError
from plc.io import IODriver
from plc.memory import Accessor, check_value
from plc.program import Network, Program
from plc.tags import Symbols, TagTable
from plc.trace import Recorder, TraceWriter, encode, open_writer

CLOCK_PERIODS_MS = (100, 200, 400, 500, 800, 1000, 1600, 2000)
"""Clock memory bits 0..7: 10, 5, 2.5, 2, 1.25, 1, 0.625, 0.5 Hz."""
CLOCK_STEP_NS = math.gcd(*CLOCK_PERIODS_MS) * 1_000_000 // 2
"""50 ms: every half period is a multiple of it, so the clock byte is constant within one step."""

FIRST_SCAN, DIAG_STATUS_UPDATE, ALWAYS_TRUE, ALWAYS_FALSE = 0x01, 0x02, 0x04, 0x08


class CPU:
    """A CPU 1214C-like executor of one `Program` over one tag table and one I/O driver."""

    def __init__(self, program: Program, tags: TagTable, io: IODriver, clock: Any,
                 config: CPUConfig | None = None,
                 trace: Any = None) -> None:
        self.program, self.tags, self.io, self.clock = program, tags, io, clock
        self.config = config or CPUConfig()
        self.memory = tags.memory()
        self._symbols = Symbols(tags, self.memory)
        self._i = self.memory.areas["I"]
        self._q = self.memory.areas["Q"]
        self._m = self.memory.areas["M"]
        self.mode = "STOP"
        self.stop_reason: str | None = None
        self.scan_count = 0
        self.diagnostics: list[dict[str, Any]] = []
        self.last_cycle_ns = 0
        self.last_lateness_ns = 0
        self._started = False
        self._in_scan = False
        self._stop_request: str | None = None
        self._pending: deque[tuple[str, Accessor, Any]] = deque()
        self._modifies: deque[tuple[str, Accessor, Any]] = deque()
        self._forces: dict[str, tuple[Accessor, Any]] = {}
        self._forced_in: tuple[tuple[Callable, Any], ...] = ()
        self._forced_out: tuple[tuple[Callable, Any], ...] = ()
        self.cycle_end_hooks: list[Callable[[], None]] = []
        """Called at the end of every cycle and on entering STOP, in the CPU's thread:
        what they see is the image as the cycle left it, never half a scan."""
        self._t0 = 0
        self._clock_step: int | None = None
        self._clock_byte = 0
        self._deadline = 0
        self._retained = [(t.location.key, t.location.bytes_span()) for t in tags if t.retain]
        self._safe = [self._writable(target, value, "safe_outputs")
                      for target, value in self.config.safe_outputs.items()]
        for acc, _ in self._safe:
            if acc.address.area != "Q":
                raise AccessError(f"safe_outputs: {acc.address} is not an output")
        if isinstance(trace, (str, Path)):
            trace = open_writer(trace)
        elif isinstance(trace, IOBase):
            trace = TraceWriter(trace)              # a text stream; anything else is a writer of records
        self._recorder = Recorder(trace, tags, self.memory) if trace is not None else None
        context = TracingContext if trace is not None else ScanContext
        self.ctx = context(self._symbols, self.stop)

    # -- mode changes ---------------------------------------------------------

    def startup(self) -> None:
        """STOP -> STARTUP -> RUN: clear images and non-retentive memory, run OB100."""
        self.mode = "STARTUP"
        self.stop_reason = None
        self._stop_request = None
        self._started = True
        for net in self.program.networks + self.program.time_error:
            prepare = getattr(net, "prepare", None)     # a Program takes any object with run(s)
            try:
                if prepare is not None:
                    prepare(self.ctx)
            except Exception as exc:                    # a network that cannot be built: no RUN
                self._fail(exc, net)
        t = self.clock.now_ns()
        self._t0 = self._deadline = t
        self._clock_step = None
        kept = [(key, span, bytes(self.memory.areas[key][span.start:span.stop]))
                for key, span in self._retained]
        for buf in self.memory.areas.values():
            buf[:] = bytes(len(buf))
        for key, span, data in kept:
            self.memory.areas[key][span.start:span.stop] = data
        self.scan_count = 0
        self._set_system_memory(t, first=True)
        ctx = self.ctx
        ctx.now_ns, ctx.now_ms, ctx.first_scan, ctx.event = t, t // 1_000_000, True, None
        self._in_scan = True                # a stop requested by OB100 takes effect after it
        records, failure = self._run_block(self.program.startup, "OB100")
        self._in_scan = False
        self._log(t, "startup", "STOP -> RUN")
        if self._recorder is not None:
            if not self._recorder.started:
                self._recorder.header(self._header())
            self._recorder.startup(t, records, error=_describe(*failure) if failure else None)
        if failure is not None:
            self._fail(*failure)
        self.mode = "RUN"
        if self._stop_request is not None:
            self._enter_stop(self._stop_request)

    def stop(self, reason: str = "stop requested") -> None:
        """Go to STOP; from inside a scan (or another thread mid-scan) at the end of the cycle."""
        if self._in_scan:
            self._stop_request = self._stop_request or reason
        elif self.mode != "STOP":
            self._enter_stop(reason)

    def _enter_stop(self, reason: str) -> None:
        self.mode = "STOP"
        self.stop_reason = reason
        self._stop_request = None
        self._q[:] = bytes(len(self._q))
        for acc, value in self._safe:
            acc.set(value)
        t = self.clock.now_ns()
        self.io.write_outputs(bytes(self._q), t)
        self._log(t, "stop", reason)
        if self._recorder is not None:
            self._recorder.stop(t, reason)
        for hook in self.cycle_end_hooks:
            hook()

    def close(self) -> None:
        """Close the trace (a compact trace finishes its last frame)."""
        if self._recorder is not None:
            self._recorder.writer.close()

    @property
    def trace(self) -> Any:
        """The trace writer, or None when untraced."""
        return self._recorder.writer if self._recorder is not None else None

    # -- the cycle ------------------------------------------------------------

    def scan(self) -> None:
        """One RUN cycle (see the module docstring for the order)."""
        if self.mode != "RUN":
            raise PLCError(f"scan() in {self.mode}: call startup() first"
                           + (f" (stopped: {self.stop_reason})" if self.stop_reason else ""))
        clock, ctx, rec = self.clock, self.ctx, self._recorder
        start = clock.begin_cycle()
        if self.scan_count == 0:
            self._deadline = start          # the cycle grid starts at the first cycle
        self.last_lateness_ns = start - self._deadline
        self._in_scan = True
        outputs = bytes(self._q)
        self.io.write_outputs(outputs, start)
        self.io.read_inputs(self._i, start)
        raw_inputs = bytes(self._i) if rec is not None else b""
        writes = self._drain(self._pending)
        modifies = self._drain(self._modifies)
        for set_, value in self._forced_in:
            set_(value)
        self._set_system_memory(start, first=self.scan_count == 0)
        ctx.now_ns, ctx.now_ms, ctx.first_scan, ctx.event = start, start // 1_000_000, self.scan_count == 0, None
        if rec is None:
            net = None
            try:
                for net in self.program.networks:
                    net.run(ctx)
            except Exception as exc:
                self._fail(exc, net)
        else:
            records, failure = self._run_block(self.program.networks, None)
            if failure is not None:
                rec.scan(self.scan_count + 1, start, clock.now_ns() - start, raw_inputs, outputs,
                         writes, modifies, self.forces, records, [], error=_describe(*failure))
                self._fail(*failure)
        for set_, value in self._forced_out:
            set_(value)
        self.scan_count += 1
        end = clock.end_cycle(start)
        elapsed = self.last_cycle_ns = end - start
        events = self._monitor(end, elapsed)
        self._in_scan = False
        if rec is not None:
            rec.scan(self.scan_count, start, elapsed, raw_inputs, outputs, writes, modifies,
                     self.forces, records, events)
        for hook in self.cycle_end_hooks:
            hook()
        if self._stop_request is not None:
            self._enter_stop(self._stop_request)
            return
        min_ns = self.config.min_cycle_ms * 1_000_000
        if min_ns:
            self._deadline += min_ns
            if self._deadline < end:        # overran the period: restart the grid, no catch-up burst
                self._deadline = end
            clock.wait_until(self._deadline)
        else:
            self._deadline = end

    def run(self, cycles: int | None = None, until: int | Callable[["CPU"], bool] | None = None) -> int:
        """Scan until `cycles` are done, `until` (a time in ns, or a predicate) holds, or STOP."""
        if not self._started:
            self.startup()
        done = 0
        while self.mode == "RUN" and (cycles is None or done < cycles):
            if until is not None and (until(self) if callable(until) else self.clock.now_ns() >= until):
                break
            self.scan()
            done += 1
        return done

    def _run_block(self, networks: tuple[Network, ...], block: str | None
                   ) -> tuple[list[dict[str, Any]], tuple[Exception, Network] | None]:
        """Run networks, with per-network records when tracing; a failure is returned, not raised."""
        ctx = self.ctx
        traced = isinstance(ctx, TracingContext)
        records: list[dict[str, Any]] = []
        for net in networks:
            ctx.begin_network()
            try:
                net.run(ctx)
            except Exception as exc:
                return records, (exc, net)
            finally:
                if traced:
                    reads, writes, externals = ctx.reads, ctx.writes, ctx.externals
                    if reads or writes or externals:
                        entry: dict[str, Any] = {"n": net.number if block is None else f"{block}.{net.number}"}
                        if reads:
                            entry["r"] = reads
                        if writes:
                            entry["w"] = writes
                        if externals:
                            entry["x"] = encode(externals)
                        records.append(entry)
        return records, None

    def _fail(self, exc: Exception, net: Network | None) -> None:
        number = getattr(net, "number", None)
        self._in_scan = False
        self._enter_stop(_describe(exc, net))
        raise ProgramError(f"{_describe(exc, net)}; CPU in STOP", number) from exc

    def _monitor(self, end: int, elapsed: int) -> list[dict[str, Any]]:
        max_ns = self.config.max_cycle_ms * 1_000_000
        if elapsed <= max_ns:
            return []
        if elapsed > 2 * max_ns:
            reason = f"maximum cycle time {self.config.max_cycle_ms} ms exceeded twice in one cycle"
            self._stop_request = self._stop_request or reason
            return [{"kind": "stop", "cycle_ns": elapsed, "max_ns": max_ns}]
        event = {"kind": "time_error", "cycle_ns": elapsed, "max_ns": max_ns}
        self._log(end, "time_error", f"cycle {elapsed / 1e6:.3f} ms > {self.config.max_cycle_ms} ms (OB80)")
        if self.program.time_error:
            self.ctx.event = event
            records, failure = self._run_block(self.program.time_error, "OB80")
            self.ctx.event = None
            if failure is not None:
                self._fail(*failure)
            event = {**event, "networks": records}
        return [event]

    def _set_system_memory(self, t: int, first: bool) -> None:
        cfg = self.config
        if cfg.system_memory_byte is not None:
            self._m[cfg.system_memory_byte] = ALWAYS_TRUE | (FIRST_SCAN if first else 0)
        if cfg.clock_memory_byte is not None:
            e = t - self._t0
            step = e // CLOCK_STEP_NS
            if step != self._clock_step:
                self._clock_step = step
                byte = 0
                for bit, period in enumerate(CLOCK_PERIODS_MS):
                    p = period * 1_000_000
                    if e % p >= p // 2:     # low for the first half period after STARTUP, then 1:1
                        byte |= 1 << bit
                self._clock_byte = byte
            self._m[cfg.clock_memory_byte] = self._clock_byte

    # -- access from outside (HMI, tools) ------------------------------------

    @property
    def now_ns(self) -> int:
        return self.clock.now_ns()

    @property
    def started_ns(self) -> int:
        """The clock at the last STARTUP, after the networks were prepared: where the CPU's time begins."""
        return self._t0

    def read(self, tag: str) -> Any:
        """A tag's (or ``%`` address's) current value."""
        return self._symbols[tag]

    def queue_write(self, tag: str, value: Any) -> None:
        """An HMI/communication write: checked now, applied at the start of the next cycle."""
        self._pending.append(self._checked_write(tag, value))

    def queue_writes(self, items: list[tuple[str, Any]]) -> None:
        """Several writes that land together at the start of one cycle, or none if one is refused."""
        self._pending.extend([self._checked_write(tag, value) for tag, value in items])

    def _checked_write(self, tag: str, value: Any) -> tuple[str, Accessor, Any]:
        t = None if tag.startswith("%") else self.tags.tags.get(tag)
        if t is None and not tag.startswith("%"):
            raise KeyError(f"no tag {tag!r} in {self.tags.file}")
        if t is not None and t.access != "read-write":
            raise AccessError(f"tag {tag!r} is read-only for the HMI")
        acc, value = self._writable(tag, value, tag)
        if t is not None and ((t.min is not None and value < t.min) or (t.max is not None and value > t.max)):
            raise RangeError(f"{tag}: {value!r} outside its limits [{t.min}, {t.max}]")
        return tag, acc, value

    def modify(self, target: str, value: Any) -> None:
        """A one-off write (watch table "modify now"), applied at the start of the next cycle."""
        acc, value = self._writable(target, value, target)
        self._modifies.append((target, acc, value))

    def force(self, target: str, value: Any) -> None:
        """Force an input or output: inputs before the program, outputs after it, until unforced."""
        acc, value = self._writable(target, value, target)
        if acc.address.area not in ("I", "Q"):
            raise AccessError(f"{target}: only inputs and outputs can be forced, not {acc.address}")
        self._forces[target] = (acc, value)
        self._rebuild_forces()

    def unforce(self, target: str | None = None) -> None:
        """Remove the force on `target`, or every force."""
        if target is None:
            self._forces.clear()
        else:
            self._forces.pop(target, None)
        self._rebuild_forces()

    @property
    def forces(self) -> dict[str, Any]:
        return {k: v for k, (_, v) in self._forces.items()}

    def _rebuild_forces(self) -> None:
        items = list(self._forces.values())
        self._forced_in = tuple((a.set, v) for a, v in items if a.address.area == "I")
        self._forced_out = tuple((a.set, v) for a, v in items if a.address.area == "Q")

    def _writable(self, target: str, value: Any, label: str) -> tuple[Accessor, Any]:
        """The accessor of `target` and `value` as it would be stored (RangeError if it cannot)."""
        acc = self._symbols.accessor(target)
        return acc, check_value(acc.dtype, value, label)

    @staticmethod
    def _drain(queue: deque) -> list[list[Any]]:
        done = []
        while queue:
            target, acc, value = queue.popleft()
            acc.set(value)
            done.append([target, value])
        return done

    def _log(self, t: int, kind: str, text: str) -> None:
        self.diagnostics.append({"t_ns": t, "kind": kind, "text": text})

    def _header(self) -> dict[str, Any]:
        tags_file = Path(self.tags.file)
        return {"config": self.config.model_dump(),
                "tags_file": str(tags_file.resolve()) if tags_file.is_file() else self.tags.file,
                "networks": [[n.number, n.title] for n in self.program.networks],
                "clock": type(self.clock).__name__, "cycle_ns": getattr(self.clock, "cycle_ns", None)}


def _describe(exc: Exception, net: Network | None) -> str:
    return f"network {getattr(net, 'number', None)} raised {type(exc).__name__}: {exc}"
