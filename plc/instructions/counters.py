"""IEC counters CTU, CTD, CTUD with S7-1200 semantics.

Each counts rising edges of its count inputs (the instance remembers them; TRUE at
the first call counts) and stops at the limits of its integer type instead of
wrapping. The type is chosen at construction: ``CTU("DInt")``; default Int.
"""
from __future__ import annotations

LIMITS: dict[str, tuple[int, int]] = {
    "SInt": (-128, 127), "Int": (-32768, 32767), "DInt": (-2**31, 2**31 - 1),
    "USInt": (0, 255), "UInt": (0, 65535), "UDInt": (0, 2**32 - 1),
}


def _limits(type_name: str) -> tuple[int, int]:
    try:
        return LIMITS[type_name]
    except KeyError:
        raise ValueError(f"counter type {type_name!r}; expected one of {', '.join(LIMITS)}") from None


class CTU:
    """Up-counter: CV += 1 on each rising edge of CU up to the type's maximum; R sets CV = 0.

    Q = CV >= PV. R wins over CU.
    """

    def __init__(self, type_name: str = "Int") -> None:
        self.lo, self.hi = _limits(type_name)
        self.CV, self.Q = 0, False
        self._cu = False

    def __call__(self, s, CU: bool, R: bool = False, PV: int = 0) -> bool:
        cv = self.CV
        if R:
            cv = 0
        elif CU and not self._cu and cv < self.hi:
            cv += 1
        self.CV, self._cu, self.Q = cv, bool(CU), cv >= PV
        return self.Q


class CTD:
    """Down-counter: CV -= 1 on each rising edge of CD down to the type's minimum; LD sets CV = PV.

    Q = CV <= 0. LD wins over CD.
    """

    def __init__(self, type_name: str = "Int") -> None:
        self.lo, self.hi = _limits(type_name)
        self.CV, self.Q = 0, False
        self._cd = False

    def __call__(self, s, CD: bool, LD: bool = False, PV: int = 0) -> bool:
        cv = self.CV
        if LD:
            cv = PV
        elif CD and not self._cd and cv > self.lo:
            cv -= 1
        self.CV, self._cd, self.Q = cv, bool(CD), cv <= 0
        return self.Q


class CTUD:
    """Up-down counter: R (first) sets CV = 0, LD sets CV = PV, else edges of CU/CD count.

    Edges on both CU and CD in one scan leave CV unchanged. QU = CV >= PV, QD = CV <= 0;
    the call returns QU.
    """

    def __init__(self, type_name: str = "Int") -> None:
        self.lo, self.hi = _limits(type_name)
        self.CV, self.QU, self.QD = 0, False, True
        self._cu = self._cd = False

    def __call__(self, s, CU: bool = False, CD: bool = False, R: bool = False,
                 LD: bool = False, PV: int = 0) -> bool:
        up, down = CU and not self._cu, CD and not self._cd
        if R:
            self.CV = 0
        elif LD:
            self.CV = PV
        elif up and not down and self.CV < self.hi:
            self.CV += 1
        elif down and not up and self.CV > self.lo:
            self.CV -= 1
        self._cu, self._cd = bool(CU), bool(CD)
        self.QU, self.QD = self.CV >= PV, self.CV <= 0
        return self.QU
