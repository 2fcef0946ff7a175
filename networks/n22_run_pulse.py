"""Network 22: the run pulse.

The start button sets the program's active bit through a 500 ms pulse (TP), so
that a stop landing just after the press (a count that is reset right after
the start) cannot drop the start: the bit is set again every scan of the pulse.
Any start also closes the motor-fan relay. The pulse does not override a
temperature, thermocouple, comm or button stop, nor a start the drive refused,
and it acts only in program control.
"""
from __future__ import annotations

from plc.instructions import TP
from plc.program import Network

PULSE_MS = 500


class RunPulse(Network):
    number = 22
    title = "Run pulse (500 ms)"

    def __init__(self) -> None:
        self.pulse = TP()

    def run(self, s) -> None:
        q = self.pulse(s, IN=s["Start_Button"], PT=PULSE_MS)
        blocked = (s["Stop_Temperature"] or s["Stop_TC_Fault"] or s["Comm_Fault"]
                   or s["Start_Refused"] or s["Stop_HMI"] or not s["Program_Mode"])
        if q and not blocked:
            s["Program_Active"] = True
            s["Motor_Fan"] = True
