"""The HMI's one view of a PLC: read every tag, write one, follow the changes.

Everything the web server does with the PLC goes through a `PlcLink`, so the same
server runs against the live soft-PLC (`SessionLink`), an in-memory stand-in for tests
(`MemoryLink`), or a recorded trace played back read-only (`TraceLink`, for showing the
lab without any PLC at all).
"""
from __future__ import annotations

import threading
import time
from typing import Any, Callable, Protocol, Sequence

from networks.program_file import step_table


class ReadOnlyLink(PermissionError):
    """This link has no write path."""


class PlcLink(Protocol):
    tags: Sequence[Any]
    """The tag table's tags (`name`, `type`, `access`, `unit`, `min`, `max`, `screen`, `description`)."""
    read_only: bool
    program: Any
    """The test program loaded (a `networks.program_file.TestProgram`), or None if unknown."""

    def read_all(self) -> dict[str, Any]:
        """Current value of every tag."""
        ...

    def scan_count(self) -> int:
        """Completed PLC cycles; a button press waits for it to move."""
        ...

    def write(self, name: str, value: Any) -> None:
        """Queue a write, applied at the start of the PLC's next cycle."""
        ...

    def load_program(self, program: Any) -> None:
        """Download a test program into the step table (a recipe), all in the PLC's next cycle.

        The tags are read-only for a plain write; only the server's program path, which
        checks the role and that the drum stands still, comes here."""
        ...

    def start(self) -> None: ...

    def stop(self) -> None: ...


class ChangeFeed:
    """What changed since the previous `poll()`; the server polls it at ≤ 10 Hz and pushes the result."""

    def __init__(self, link: PlcLink):
        self._link = link
        self._last: dict[str, Any] = {}

    def poll(self) -> dict[str, Any]:
        now = self._link.read_all()
        changed = {k: v for k, v in now.items() if k not in self._last or self._last[k] != v}
        self._last = now
        return changed

    @property
    def current(self) -> dict[str, Any]:
        return dict(self._last)


class MemoryLink:
    """Tags held in a dict, scanned by a thread every `cycle_s`: a PLC stand-in for tests.

    `logic(values)` runs once per scan after the queued writes, like a tiny program.
    """

    read_only = False

    def __init__(self, tags: Sequence[Any], values: dict[str, Any] | None = None,
                 logic: Callable[[dict[str, Any]], None] | None = None, cycle_s: float = 0.01, program: Any = None):
        self.tags, self.program = list(tags), program
        self.values = {t.name: _zero(t) for t in self.tags} | dict(values or {})
        self._logic, self._cycle_s = logic, cycle_s
        self._pending: list[tuple[str, Any]] = []
        self._lock = threading.Lock()
        self._scans = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def read_all(self) -> dict[str, Any]:
        with self._lock:
            return dict(self.values)

    def scan_count(self) -> int:
        return self._scans

    def write(self, name: str, value: Any) -> None:
        with self._lock:
            self._pending.append((name, value))

    def scan(self) -> None:
        with self._lock:
            for name, value in self._pending:
                self.values[name] = value
            self._pending.clear()
            if self._logic:
                self._logic(self.values)
            self._scans += 1

    def load_program(self, program: Any) -> None:
        with self._lock:
            self._pending.extend(step_table(program).items())
            self.program = program

    def set(self, name: str, value: Any) -> None:
        """The 'program' changes a tag (a test's way to move a live value)."""
        with self._lock:
            self.values[name] = value

    def start(self) -> None:
        def loop():
            while not self._stop.wait(self._cycle_s):
                self.scan()
        self._thread = threading.Thread(target=loop, name="memory-plc", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread:
            self._thread.join(timeout=2)


class SessionLink:
    """The live soft-PLC: a `job.session` Session whose CPU runs in its own thread.

    Reads go to `cpu.read`, writes to `cpu.queue_write`, which the CPU applies at the
    start of its next cycle, so an HMI write never lands in the middle of the program.
    """

    read_only = False

    def __init__(self, session, tags: Sequence[Any]):
        self.session, self.tags, self.program = session, list(tags), session.program
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def read_all(self) -> dict[str, Any]:
        cpu = self.session.cpu
        return {t.name: cpu.read(t.name) for t in self.tags}

    def scan_count(self) -> int:
        return self.session.cpu.scan_count

    def write(self, name: str, value: Any) -> None:
        self.session.cpu.queue_write(name, value)

    def load_program(self, program: Any) -> None:
        # a watch-table modify: applied together at the start of one cycle, past the HMI access check
        for tag, value in step_table(program).items():
            self.session.cpu.modify(tag, value)
        self.program = program

    def start(self) -> None:
        self._thread = threading.Thread(target=self.session.run_forever, args=(self._stop,),
                                        name="soft-plc", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread:
            self._thread.join(timeout=5)
        self.session.close()


class TraceLink:
    """A recorded trace played back in real time, read-only: the lab view with no PLC behind it.

    `values_at(scan_index)` comes from `hmi.replay.Replay`; the playback loops at the end.
    """

    read_only = True
    program = None

    def __init__(self, replay, tags: Sequence[Any], clock: Callable[[], int] = time.monotonic_ns):
        self.replay, self.tags, self._clock = replay, list(tags), clock
        self._t0 = clock()

    def _index(self) -> int:
        return self.replay.scan_index_at(self._clock() - self._t0, loop=True)

    def read_all(self) -> dict[str, Any]:
        values = self.replay.values_after_scan(self._index())
        return {t.name: values.get(t.name, _zero(t)) for t in self.tags}

    def scan_count(self) -> int:
        return self._index()

    def write(self, name: str, value: Any) -> None:
        raise ReadOnlyLink("a trace playback has no write path")

    def load_program(self, program: Any) -> None:
        raise ReadOnlyLink("a trace playback has no write path")

    def start(self) -> None:
        self._t0 = self._clock()

    def stop(self) -> None:
        pass


def _zero(tag) -> Any:
    kind = str(getattr(tag.type, "value", tag.type))
    return False if kind == "Bool" else 0.0 if kind == "Real" else 0
