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

from plc.instructions import R_TRIG
from plc.instructions.hsc import wrap_dint
from plc.program import Network


class RotationCount(Network):
    number = 18
    title = "Rotations since reset"

    def __init__(self) -> None:
        self.reset = R_TRIG()

    def run(self, s) -> None:
        total = s["HSC1_Count"]
        button = self.reset(s, CLK=s["Reset_Button"])
        if button or s["Count_Reset_Request"]:
            s["Count_Reset_Value"] = total
            s["Count_Reset_Request"] = False
            if button and not s["Program_Active"]:
                s["Step_Number"] = 0
                s["Cycle_Number"] = 0
                s["Program_Completed"] = False
        s["Rotations_Since_Reset"] = wrap_dint(total - s["Count_Reset_Value"])
