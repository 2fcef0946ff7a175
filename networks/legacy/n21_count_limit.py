"""Network 21: the count-limit stop trigger.

The trigger rises once the running program's rotations since reset reach the
count limit (the program is then complete), and stands while the count stays
at or above the limit, until a reset (network 18) brings it back below. A count
that coasts up to the limit after another stop does not raise it.
"""
from __future__ import annotations

from plc.program import Network


class CountLimit(Network):
    number = 21
    title = "Count limit"

    def run(self, s) -> None:
        reached = s["Rotations_Since_Reset"] >= s["Count_Limit"]
        s["Count_Limit_Reached"] = reached
        standing = s["Stop_Count_Limit"]
        trigger = reached and (s["Program_Active"] or standing)
        if trigger and not standing:
            s["Program_Completed"] = True
        s["Stop_Count_Limit"] = trigger
