"""Edge detection: R_TRIG / F_TRIG instances, and P / N contacts with a memory bit.

`R_TRIG` and `F_TRIG` keep their memory in the instance; `P` and `N` (also called
as `P_TRIG` / `N_TRIG`) keep it in a memory bit of the CPU named by a tag or
address, as the LAD contacts ``-|P|-`` and ``-|N|-`` do, so it survives between
scans, is traced, and follows STARTUP's clearing of non-retentive memory.
"""
from __future__ import annotations


class R_TRIG:
    """Q is TRUE for the one scan in which CLK goes from FALSE to TRUE."""

    def __init__(self) -> None:
        self.Q = False
        self._m = False

    def __call__(self, s, CLK: bool) -> bool:
        if CLK:
            self.Q, self._m = not self._m, True
        else:
            self.Q = self._m = False
        return self.Q


class F_TRIG:
    """Q is TRUE for the one scan in which CLK goes from TRUE to FALSE."""

    def __init__(self) -> None:
        self.Q = False
        self._m = False

    def __call__(self, s, CLK: bool) -> bool:
        if CLK:
            self.Q, self._m = False, True
        else:
            self.Q, self._m = self._m, False
        return self.Q


def P(s, CLK: bool, M: str) -> bool:
    """Rising-edge contact: TRUE when CLK is TRUE and the memory bit `M` was FALSE; stores CLK in `M`."""
    clk = bool(CLK)
    edge = clk and not s[M]
    s[M] = clk
    return edge


def N(s, CLK: bool, M: str) -> bool:
    """Falling-edge contact: TRUE when CLK is FALSE and the memory bit `M` was TRUE; stores CLK in `M`."""
    clk = bool(CLK)
    edge = s[M] and not clk
    s[M] = clk
    return edge


P_TRIG, N_TRIG = P, N
