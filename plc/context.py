"""The scan context `s` a network sees: tags by name, time, first scan, externals.

Two classes with one interface. `ScanContext` does nothing but the access; the
CPU swaps in `TracingContext` when a trace is recorded, so untraced runs pay no
per-access cost for tracing at all.
"""
from __future__ import annotations

from typing import Any, Callable

from plc.tags import Symbols


class ScanContext:
    """`s["Tag"]` reads, `s["Tag"] = v` writes (range-checked); ``%`` addresses work too.

    Attributes set by the CPU each cycle: `now_ns` and `now_ms` (the cycle's start,
    the same for every network of the cycle), `first_scan` (True in the first cycle
    after STARTUP; `initial_call` is the same for our single-instance blocks), and
    `event` (the time-error information inside OB80, else None).
    """

    def __init__(self, symbols: Symbols, stop: Callable[[str], None]) -> None:
        self._symbols = symbols
        self._get: dict[str, Callable[[], Any]] = {}
        self._set: dict[str, Callable[[Any], None]] = {}
        self._stop = stop
        self.now_ns = 0
        self.now_ms = 0
        self.first_scan = False
        self.event: dict[str, Any] | None = None

    @property
    def initial_call(self) -> bool:
        return self.first_scan

    def _bind(self, name: str) -> tuple[Callable[[], Any], Callable[[Any], None]]:
        acc = self._symbols.accessor(name)
        self._get[name], self._set[name] = acc.get, acc.set
        return acc.get, acc.set

    # The accessors never raise KeyError, so a KeyError here means "not bound yet".
    def __getitem__(self, name: str) -> Any:
        try:
            return self._get[name]()
        except KeyError:
            return self._bind(name)[0]()

    def __setitem__(self, name: str, value: Any) -> None:
        try:
            self._set[name](value)
        except KeyError:
            self._bind(name)[1](value)

    def external(self, key: str, poll: Callable[[], Any]) -> Any:
        """A result from outside the program (a Modbus reply): `poll()` live, the record in replay.

        `poll` must not block; it returns None while nothing has arrived. Results
        must be JSON-like (None, bool, int, float, str, bytes, lists, str-keyed dicts).
        """
        return poll()

    def stop(self, reason: str) -> None:
        """The STP instruction: the CPU goes to STOP at the end of this cycle."""
        self._stop(reason)

    def begin_network(self) -> None:
        """Hook for the tracing subclass; untraced it is never called."""


class TracingContext(ScanContext):
    """Records, per network, each tag read and written (with values) and external results.

    In replay `replay` is set: external results then come from the trace, not from `poll`.
    """

    def __init__(self, symbols: Symbols, stop: Callable[[str], None]) -> None:
        super().__init__(symbols, stop)
        self.replay: Callable[[str], Any] | None = None
        self._both: dict[str, tuple[Callable[[], Any], Callable[[Any], None]]] = {}
        self.reads: dict[str, Any] = {}
        self.writes: dict[str, Any] = {}
        self.externals: list[list[Any]] = []

    def begin_network(self) -> None:
        self.reads, self.writes, self.externals = {}, {}, []

    def __getitem__(self, name: str) -> Any:
        try:
            value = self._get[name]()
        except KeyError:
            value = self._bind(name)[0]()
        self.reads[name] = value
        return value

    def __setitem__(self, name: str, value: Any) -> None:
        try:
            get, set_ = self._both[name]
        except KeyError:
            get, set_ = self._both[name] = self._bind(name)
        set_(value)
        self.writes[name] = get()          # as stored: a Real rounded to single precision

    def external(self, key: str, poll: Callable[[], Any]) -> Any:
        result = self.replay(key) if self.replay is not None else poll()
        if result is not None:
            self.externals.append([key, result])
        return result
