"""Network 22: the run pulse.

The start button sets the program's active bit through a 500 ms pulse (TP)
rather than for one scan. What it guards (thesis §3.5): with the count limit
already reached, a start makes the restart rule reset the count, but that reset
lands after the press (network 18, next scan). Until it has, the count-limit
trigger still stands, and a bit set only once would be dropped again by
network 17. Set on every scan of the pulse, the bit comes up as soon as that
stale trigger has gone. Any start also closes the motor-fan relay.

`Run_Pulse` shows the pulse while it holds. It never fights a stop: a stop
trigger that rises during the pulse (a count limit reached within the 500 ms
included), the stop button, a comm fault, a start the drive refused, or
leaving program control ends it for good, so the program stops once.
`Run_Pulse_Stale` marks a count-limit trigger that already stood at the press:
the pulse waits for it to go instead of giving up.
"""
from __future__ import annotations

from plc.instructions import R_TRIG, TP
from plc.program import Network

PULSE_MS = 500


class RunPulse(Network):
    number = 22
    title = "Run pulse (500 ms)"

    def __init__(self) -> None:
        self.pulse = TP()
        self.began = R_TRIG()

    def run(self, s) -> None:
        q = self.pulse(s, IN=s["Start_Button"], PT=PULSE_MS)
        limit = s["Stop_Count_Limit"]
        began = self.began(s, CLK=q)
        stale = (began or s["Run_Pulse_Stale"]) and limit
        s["Run_Pulse_Stale"] = stale
        stop = (limit and not stale or s["Stop_Temperature"] or s["Stop_TC_Fault"] or s["Comm_Fault"]
                or s["Stop_HMI"] or s["Start_Refused"] or s["Stop_Write_Fault"] or not s["Program_Mode"])
        holds = q and (began or s["Run_Pulse"]) and not stop
        s["Run_Pulse"] = holds
        if holds and not limit:
            s["Program_Active"] = True
            s["Motor_Fan"] = True
