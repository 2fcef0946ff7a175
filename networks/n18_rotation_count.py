"""Network 18: rotations since reset.

HSC1 counts one pulse per drum revolution (%ID1000). On the reset button, or
when the restart rule (network 20) asks for it, the current total is stored;
rotations since reset = total - stored value (DInt arithmetic, so it survives
the counter rolling over). This is the one place the count is reset, so a
reset the restart rule asks for lands here in the next scan, after the start
press: the window the run pulse of network 22 bridges. A reset button while
the program is not running also rewinds the cyclic program to its start.
"""
from __future__ import annotations

from plc.ladder import NC, NO, P, R, SUB, Coil, LadderNetwork, MOVE, Parallel, Rung


class RotationCount(LadderNetwork):
    def __init__(self) -> None:
        super().__init__(18, "Rotations since reset", [
            Rung(MOVE(IN="HSC1_Count", OUT1="#total")),
            Rung(P("Reset_Button", "#Reset_M"), Coil("#button")),
            Rung(Parallel(NO("#button"), NO("Count_Reset_Request")),
                 Parallel(MOVE(IN="#total", OUT1="Count_Reset_Value"), R("Count_Reset_Request"),
                          (NO("#button"), NC("Program_Active"),
                           Parallel(MOVE(IN=0, OUT1="Step_Number"), MOVE(IN=0, OUT1="Cycle_Number"),
                                    R("Program_Completed")))),
                 comment="store the total; a reset button while stopped also rewinds the cyclic program"),
            Rung(SUB(type_name="DInt", IN1="#total", IN2="Count_Reset_Value", OUT="Rotations_Since_Reset"),
                 comment="in DInt arithmetic: a roll-over of HSC1 is harmless"),
        ], comment=__doc__)
