"""IEC timers (IEC_TIMER) with S7-1200 semantics. PT and ET are Time values in integer ms.

Each timer is an object (its instance data block) called once per scan:
``q = ton(s, IN=..., PT=ms)``; afterwards ``.Q`` and ``.ET`` hold the outputs.
Time is the cycle's start (``s.now_ns``), so every timer of a cycle sees one instant.
The instance starts with IN remembered as FALSE: TRUE at the first call is a rising edge.
"""
from __future__ import annotations

_MS = 1_000_000


def _bad_pt(PT: int) -> ValueError:
    # Each timer checks PT inline and calls this only to fail: timers run every
    # scan, and a Python call costs about as much as the rest of a TON.
    return ValueError(f"PT must be >= 0 ms, got {PT}")


class TP:
    """Pulse: a rising edge of IN gives Q = TRUE for PT.

    Not retriggerable (edges during the pulse are ignored) and deaf to IN falling
    mid-pulse. After the pulse ET stays at PT while IN is TRUE and returns to 0
    once IN is FALSE.
    """

    def __init__(self) -> None:
        self.Q, self.ET = False, 0
        self._in, self._running, self._start = False, False, 0

    def __call__(self, s, IN: bool, PT: int) -> bool:
        if PT < 0:
            raise _bad_pt(PT)
        now, pt = s.now_ns, int(PT) * _MS
        if self._running and now - self._start >= pt:
            self._running = False
        if not self._running and IN and not self._in:
            self._running, self._start = True, now
        if self._running:
            elapsed = now - self._start
            self.Q = elapsed < pt
            self.ET = min(elapsed, pt) // _MS
            if not self.Q:
                self._running = False
        else:
            self.Q = False
            self.ET = PT if IN else 0     # a finished pulse shows ET = PT while IN stays TRUE
        self._in = bool(IN)
        return self.Q


class TON:
    """On-delay: Q becomes TRUE when IN has been TRUE for PT; IN falling resets ET and Q."""

    def __init__(self) -> None:
        self.Q, self.ET = False, 0
        self._in, self._start = False, 0

    def __call__(self, s, IN: bool, PT: int) -> bool:
        if PT < 0:
            raise _bad_pt(PT)
        if IN:
            now = s.now_ns
            if not self._in:
                self._in, self._start = True, now
            elapsed, pt = now - self._start, int(PT) * _MS
            if elapsed >= pt:
                self.Q, self.ET = True, pt // _MS
            else:
                self.Q, self.ET = False, elapsed // _MS
        else:
            self.Q, self.ET, self._in = False, 0, False
        return self.Q


class TOF:
    """Off-delay: Q follows IN up at once and drops PT after IN falls; IN rising resets ET.

    After the delay ET stays at PT until IN is TRUE again.
    """

    def __init__(self) -> None:
        self.Q, self.ET = False, 0
        self._in, self._timing, self._start = False, False, 0

    def __call__(self, s, IN: bool, PT: int) -> bool:
        if PT < 0:
            raise _bad_pt(PT)
        now, pt = s.now_ns, int(PT) * _MS
        if IN:
            self.Q, self.ET, self._timing = True, 0, False
        else:
            if self._in:
                self._timing, self._start = True, now
            if self._timing:
                elapsed = now - self._start
                if elapsed >= pt:
                    self.Q, self.ET, self._timing = False, PT, False
                else:
                    self.ET = elapsed // _MS
        self._in = bool(IN)
        return self.Q


class TONR:
    """Time accumulator: ET adds up the time IN is TRUE, kept while IN is FALSE; R resets.

    Q = ET >= PT. While R is TRUE, ET and Q stay 0 whatever IN does.
    """

    def __init__(self) -> None:
        self.Q, self.ET = False, 0
        self._in, self._start, self._banked = False, 0, 0

    def __call__(self, s, IN: bool, R: bool = False, PT: int = 0) -> bool:
        if PT < 0:
            raise _bad_pt(PT)
        now, pt = s.now_ns, int(PT) * _MS
        if R:
            self._banked, self._in = 0, False
            self.Q, self.ET = False, 0
            return False
        if IN and not self._in:
            self._start = now
        if not IN and self._in:
            self._banked += now - self._start
        total = self._banked + (now - self._start if IN else 0)
        self.Q = total >= pt
        self.ET = min(total, pt) // _MS
        self._in = bool(IN)
        return self.Q
