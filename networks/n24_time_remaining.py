"""Network 24: time remaining [s] = remaining rotations / rotational frequency.

As the thesis does it: the remaining rotations to the count limit over the
wanted drum frequency of the active step (so for a multi-speed program it is
the time at the current speed).
"""
from __future__ import annotations

from plc.ladder import CMP, DIV, MAX, NOT, SUB, LadderNetwork, MOVE, Rung


class TimeRemaining(LadderNetwork):
    def __init__(self) -> None:
        super().__init__(24, "Time remaining", [
            Rung(SUB(IN1="Count_Limit", IN2="Rotations_Since_Reset", OUT="#left"),
                 MAX(IN1="#left", IN2=0, OUT="#remaining")),
            Rung(CMP("Drum_Hz_Wanted", ">", 0), DIV(IN1="#remaining", IN2="Drum_Hz_Wanted", OUT="Time_Remaining_s")),
            Rung(CMP("Drum_Hz_Wanted", ">", 0), NOT(), MOVE(IN=0.0, OUT1="Time_Remaining_s"),
                 comment="standing still: no time to show"),
        ], comment=__doc__)
