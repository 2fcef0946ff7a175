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

from plc.ladder import NC, NO, P, R, S, LadderNetwork, MOVE, Parallel, Rung


class RestartRule(LadderNetwork):
    def __init__(self) -> None:
        super().__init__(20, "Restart rule (inferred)", [
            Rung(P("Start_Button", "#Start_M"), NO("Program_Mode"), NC("Start_Refused"), NO("Count_Limit_Reached"),
                 Parallel(S("Count_Reset_Request"), R("Program_Completed"), MOVE(IN=1, OUT1="Step_Number"),
                          MOVE(IN=1, OUT1="Cycle_Number"), S("Step_Trigger")),
                 comment="a start at the reached limit: reset the count (network 18, next scan), from step 1"),
        ], comment=__doc__)
