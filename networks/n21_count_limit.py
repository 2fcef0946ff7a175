"""Network 21: the count-limit stop trigger.

The trigger is set once the active program's rotations since reset reach the
count limit; the program is then complete.
"""
from __future__ import annotations

from plc.program import Network


class CountLimit(Network):
    number = 21
    title = "Count limit"

    def run(self, s) -> None:
        reached = s["Rotations_Since_Reset"] >= s["Count_Limit"]
        s["Count_Limit_Reached"] = reached
        trigger = reached and s["Program_Active"]
        if trigger and not s["Stop_Count_Limit"]:
            s["Program_Completed"] = True
        s["Stop_Count_Limit"] = trigger
