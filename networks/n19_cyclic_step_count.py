"""Network 19: the cyclic program's step counter.

Same as network 18 for the current step: on the trigger from network 16 (a step
has begun) the current HSC total is stored and the trigger cleared;
step rotations = total - stored value.
"""
from __future__ import annotations

from plc.ladder import NO, R, SUB, LadderNetwork, MOVE, Parallel, Rung


class CyclicStepCount(LadderNetwork):
    def __init__(self) -> None:
        super().__init__(19, "Cyclic program: step counter", [
            Rung(MOVE(IN="HSC1_Count", OUT1="#total")),
            Rung(NO("Step_Trigger"), Parallel(MOVE(IN="#total", OUT1="Step_Reset_Value"), R("Step_Trigger"))),
            Rung(SUB(type_name="DInt", IN1="#total", IN2="Step_Reset_Value", OUT="Step_Rotations")),
        ], comment=__doc__)
