"""Bistable flip-flops with the S7 names and pins.

On the S7 the dominant input carries the "1": SR has inputs S and R1 and is
reset-dominant; RS has inputs R and S1 and is set-dominant. IEC 61131-3 uses the
same names the other way round (its SR has S1 and is set-dominant, its RS has R1
and is reset-dominant); the pin names, not the block names, say which input wins.
"""
from __future__ import annotations


class SR:
    """Set/reset flip-flop, reset dominant: both S and R1 TRUE -> Q = FALSE."""

    def __init__(self) -> None:
        self.Q = False

    def __call__(self, s, S: bool, R1: bool) -> bool:
        if R1:
            self.Q = False
        elif S:
            self.Q = True
        return self.Q


class RS:
    """Reset/set flip-flop, set dominant: both R and S1 TRUE -> Q = TRUE."""

    def __init__(self) -> None:
        self.Q = False

    def __call__(self, s, R: bool, S1: bool) -> bool:
        if S1:
            self.Q = True
        elif R:
            self.Q = False
        return self.Q
