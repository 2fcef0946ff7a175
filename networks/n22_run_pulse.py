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
included), the stop button, a comm fault, a start the drive refused, a write
fault, or leaving program control ends it for good, so the program stops once.
`Run_Pulse_Stale` marks a count-limit trigger that already stood at the press:
the pulse waits for it to go instead of giving up.
"""
from __future__ import annotations

from plc.ladder import NC, NO, R_TRIG, S, TP, Coil, Const, LadderNetwork, Parallel, Rung

PULSE_MS = 500


class RunPulse(LadderNetwork):
    def __init__(self) -> None:
        super().__init__(22, "Run pulse (500 ms)", [
            Rung(NO("Start_Button"), TP("Pulse", PT=Const(PULSE_MS, "ms")), Coil("#q"), R_TRIG("Began"), Coil("#began"),
                 comment="the pulse, and the scan it begins in"),
            Rung(Parallel(NO("#began"), NO("Run_Pulse_Stale")), NO("Stop_Count_Limit"), Coil("Run_Pulse_Stale"),
                 Coil("#stale"), comment="a count limit that stood at the press: wait for network 18's reset"),
            Rung(Parallel((NO("Stop_Count_Limit"), NC("#stale")), NO("Stop_Temperature"), NO("Stop_TC_Fault"),
                          NO("Comm_Fault"), NO("Stop_HMI"), NO("Start_Refused"), NO("Stop_Write_Fault"), NC("Program_Mode")),
                 Coil("#stop"), comment="anything that ends the pulse for good"),
            Rung(NO("#q"), Parallel(NO("#began"), NO("Run_Pulse")), NC("#stop"), Coil("Run_Pulse"),
                 NC("Stop_Count_Limit"), Parallel(S("Program_Active"), S("Motor_Fan")),
                 comment="the active bit on every scan of the pulse, once the stale trigger has gone"),
        ], comment=__doc__)
