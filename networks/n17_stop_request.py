"""Network 17: the stop request.

Once at least one stop trigger is active (count limit N21, temperature N26, the
HMI stop button, the inferred thermocouple-fault N27 and comm-loss N15
triggers, a speed or run write that failed while the drive ran, N5, and a drive
that stopped by itself, the inferred N30), drop
the active bit and the motor-fan bit. Each trigger's rising edge asks network
16 for a stop write and records why (Stop_Reason), and cancels a start or a
step's speed not yet loaded, so no run goes out after the stop.
"""
from __future__ import annotations

from plc.ladder import ADD, MIN, NO, P, R, S, Coil, Const, LadderNetwork, MOVE, Parallel, Rung

TRIGGERS = (  # tag, Stop_Reason code
    ("Stop_Count_Limit", 1),
    ("Stop_Temperature", 2),
    ("Stop_HMI", 3),
    ("Stop_TC_Fault", 4),
    ("Stop_Comm", 5),
    ("Stop_Write_Fault", 6),
    ("Stop_Drive", 7),
)
REASONS = {1: "count limit", 2: "temperature", 3: "stop button", 4: "thermocouple fault", 5: "comm loss",
           6: "write failed", 7: "drive stopped by itself"}


class StopRequest(LadderNetwork):
    def __init__(self) -> None:
        rungs = [Rung(NO("Stop_Button"), Coil("Stop_HMI"))]
        for tag, reason in TRIGGERS:
            rungs.append(Rung(
                P(tag, f"#{tag}_M"),
                Parallel(S("Req_Stop"), S("Write_Pending"), MOVE(IN=Const(reason, REASONS[reason]), OUT1="Stop_Reason"),
                         (ADD(IN1="Stop_Count", IN2=1, OUT="#count"),
                          MIN(IN1="#count", IN2=Const(32767, "Int max"), OUT="Stop_Count")),
                         R("Req_Speed"), R("Req_Run")),
                comment=f"{REASONS[reason]}: ask for a stop write (networks 6-14 run before 16: no new read first); "
                        "a start or a step's speed not yet loaded is cancelled"))
        rungs.append(Rung(Parallel(*(NO(tag) for tag, _ in TRIGGERS)), Coil("Stop_Request"),
                          Parallel(R("Program_Active"), R("Motor_Fan")),
                          comment="any trigger standing: nothing runs"))
        super().__init__(17, "Stop request", rungs, comment=__doc__)
