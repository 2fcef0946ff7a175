"""Network 24: time remaining [s] = remaining rotations / rotational frequency.

As the thesis does it: the remaining rotations to the count limit over the
wanted drum frequency of the active step (so for a multi-speed program it is
the time at the current speed).
"""
from __future__ import annotations

from plc.program import Network


class TimeRemaining(Network):
    number = 24
    title = "Time remaining"

    def run(self, s) -> None:
        remaining = max(s["Count_Limit"] - s["Rotations_Since_Reset"], 0)
        hz = s["Drum_Hz_Wanted"]
        s["Time_Remaining_s"] = remaining / hz if hz > 0 else 0.0
