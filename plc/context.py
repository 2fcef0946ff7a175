"""The scan context `s` a network sees: tags by name, time, first scan, externals.

Two classes with one interface. `ScanContext` does nothing but the access; the
CPU swaps in `TracingContext` when a trace is recorded, so untraced runs pay no
per-access cost for tracing at all.
"""
from __future__ import annotations

import struct
from typing import Any, Callable

from plc.tags import Symbols

_Slot = tuple[bytearray, int, int, Callable | None, Callable | None]
"""A bound tag: its buffer, byte offset, bit mask (0 unless Bool), struct unpack_from and pack_into."""


class ScanContext:
    """`s["Tag"]` reads, `s["Tag"] = v` writes (range-checked); ``%`` addresses work too.

    Attributes set by the CPU each cycle: `now_ns` and `now_ms` (the cycle's start,
    the same for every network of the cycle), `first_scan` (True in the first cycle
    after STARTUP; `initial_call` is the same for our single-instance blocks), and
    `event` (the time-error information inside OB80, else None).
    """

    def __init__(self, symbols: Symbols, stop: Callable[[str], None]) -> None:
        self._symbols = symbols
        self._slots: dict[str, _Slot] = {}
        self._stop = stop
        self.now_ns = 0
        self.now_ms = 0
        self.first_scan = False
        self.event: dict[str, Any] | None = None

    @property
    def initial_call(self) -> bool:
        return self.first_scan

    def _bind(self, name: str) -> _Slot:
        acc = self._symbols.accessor(name)
        a, fmt = acc.address, acc.dtype.fmt
        st = struct.Struct(fmt) if fmt else None
        slot = self._slots[name] = (self._symbols.memory.areas[a.key], a.byte,
                                    0 if a.bit is None else 1 << a.bit,
                                    st and st.unpack_from, st and st.pack_into)
        return slot

    def slot(self, name: str) -> _Slot:
        """Where a tag lives: (buffer, byte offset, bit mask or 0, unpack_from, pack_into); for compiled code."""
        return self._slots.get(name) or self._bind(name)

    # The memory access is done here, not through the accessor's closures: one
    # Python frame per access instead of two is most of the scan's cost saved.
    def __getitem__(self, name: str) -> Any:
        try:
            buf, off, mask, unpack, _ = self._slots[name]
        except KeyError:
            buf, off, mask, unpack, _ = self._bind(name)
        if mask:
            return buf[off] & mask != 0
        return unpack(buf, off)[0]

    def __setitem__(self, name: str, value: Any) -> None:
        try:
            buf, off, mask, _, pack = self._slots[name]
        except KeyError:
            buf, off, mask, _, pack = self._bind(name)
        if mask:
            if value is True:
                buf[off] |= mask
            elif value is False:
                buf[off] &= ~mask
            else:                           # 1, 0 or a refusal: the accessor's checked write
                self._symbols.accessor(name).set(value)
        else:
            try:
                pack(buf, off, value)
            except (struct.error, OverflowError, TypeError):
                self._symbols.accessor(name).set(value)     # raises the RangeError naming the tag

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
        """Hook for the tracing subclass (it starts a network's record); a no-op here."""


class TracingContext(ScanContext):
    """Records, per network, each tag read and written (with values) and external results.

    In replay `replay` is set: external results then come from the trace, not from `poll`.
    """

    def __init__(self, symbols: Symbols, stop: Callable[[str], None]) -> None:
        super().__init__(symbols, stop)
        self.replay: Callable[[str], Any] | None = None
        self.reads: dict[str, Any] = {}
        self.writes: dict[str, Any] = {}
        self.externals: list[list[Any]] = []

    def begin_network(self) -> None:
        self.reads, self.writes, self.externals = {}, {}, []

    # The access is repeated here rather than delegated to ScanContext's: the extra
    # call per access would cost a fifth of a traced scan.
    def __getitem__(self, name: str) -> Any:
        try:
            buf, off, mask, unpack, _ = self._slots[name]
        except KeyError:
            buf, off, mask, unpack, _ = self._bind(name)
        value = self.reads[name] = buf[off] & mask != 0 if mask else unpack(buf, off)[0]
        return value

    def __setitem__(self, name: str, value: Any) -> None:
        try:
            buf, off, mask, unpack, pack = self._slots[name]
        except KeyError:
            buf, off, mask, unpack, pack = self._bind(name)
        if mask:
            if value is True:
                buf[off] |= mask
            elif value is False:
                buf[off] &= ~mask
            else:
                self._symbols.accessor(name).set(value)
            self.writes[name] = buf[off] & mask != 0
        else:
            try:
                pack(buf, off, value)
            except (struct.error, OverflowError, TypeError):
                self._symbols.accessor(name).set(value)
            self.writes[name] = unpack(buf, off)[0]      # as stored: a Real rounded to single

    def external(self, key: str, poll: Callable[[], Any]) -> Any:
        result = self.replay(key) if self.replay is not None else poll()
        if result is not None:
            self.externals.append([key, result])
        return result
