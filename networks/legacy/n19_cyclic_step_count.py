"""Network 19: the cyclic program's step counter.

Same as network 18 for the current step: on the trigger from network 16 (a step
has begun) the current HSC total is stored and the trigger cleared;
step rotations = total - stored value.
"""
from __future__ import annotations

from plc.instructions.hsc import wrap_dint
from plc.program import Network


class CyclicStepCount(Network):
    number = 19
    title = "Cyclic program: step counter"

    def run(self, s) -> None:
        total = s["HSC1_Count"]
        if s["Step_Trigger"]:
            s["Step_Reset_Value"] = total
            s["Step_Trigger"] = False
        s["Step_Rotations"] = wrap_dint(total - s["Step_Reset_Value"])
