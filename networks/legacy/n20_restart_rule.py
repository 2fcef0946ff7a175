"""Network 20 (INFERRED; the thesis states the rule in §3.2 but not the network): restart rule.

When the motor is started without a manual reset: if the count limit had been
reached, the count is reset before restarting and the cyclic program starts
again from its first step; if not, counting simply goes on.

The reset is asked of network 18, which owns the count and runs before this
network, so it lands in the scan after the press. Until then the count-limit
trigger still stands; the 500 ms run pulse (network 22) carries the start
across (thesis §3.5, network 22).
"""
from __future__ import annotations

from plc.instructions import R_TRIG
from plc.program import Network


class RestartRule(Network):
    number = 20
    title = "Restart rule (inferred)"

    def __init__(self) -> None:
        self.start = R_TRIG()

    def run(self, s) -> None:
        started = self.start(s, CLK=s["Start_Button"])
        if started and s["Program_Mode"] and not s["Start_Refused"] and s["Count_Limit_Reached"]:
            s["Count_Reset_Request"] = True
            s["Program_Completed"] = False
            s["Step_Number"], s["Cycle_Number"] = 1, 1
            s["Step_Trigger"] = True  # network 19 restarts the step count
