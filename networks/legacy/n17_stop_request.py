"""Network 17: the stop request.

Once at least one stop trigger is active (count limit N21, temperature N26, the
HMI stop button, the inferred thermocouple-fault N27 and comm-loss N15
triggers, and a speed or run write that failed while the drive ran, N5), drop
the active bit and the motor-fan bit. Each trigger's rising edge asks network
16 for a stop write and records why (Stop_Reason), and cancels a start or a
step's speed not yet loaded, so no run goes out after the stop.
"""
from __future__ import annotations

from plc.instructions import R_TRIG
from plc.program import Network

TRIGGERS = (  # tag, Stop_Reason code
    ("Stop_Count_Limit", 1),
    ("Stop_Temperature", 2),
    ("Stop_HMI", 3),
    ("Stop_TC_Fault", 4),
    ("Stop_Comm", 5),
    ("Stop_Write_Fault", 6),
)
REASONS = {1: "count limit", 2: "temperature", 3: "stop button", 4: "thermocouple fault", 5: "comm loss",
           6: "write failed"}


class StopRequest(Network):
    number = 17
    title = "Stop request"

    def __init__(self) -> None:
        self.edges = {tag: R_TRIG() for tag, _ in TRIGGERS}

    def run(self, s) -> None:
        s["Stop_HMI"] = s["Stop_Button"]
        any_active = False
        for tag, reason in TRIGGERS:
            active = s[tag]
            any_active = any_active or active
            if self.edges[tag](s, CLK=active):
                s["Req_Stop"] = True
                s["Write_Pending"] = True  # networks 6-14 run before 16: no new read before the stop is loaded
                s["Stop_Reason"] = reason
                s["Stop_Count"] = min(s["Stop_Count"] + 1, 32767)
                s["Req_Speed"] = s["Req_Run"] = False  # a start or a step's speed not yet loaded is cancelled
        s["Stop_Request"] = any_active
        if any_active:
            s["Program_Active"] = False
            s["Motor_Fan"] = False
