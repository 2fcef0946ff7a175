"""Network 15 (INFERRED; the thesis does not describe it): communication supervision.

Counts consecutive Modbus errors. Three in a row, or one "no response" (16#80C8,
which already includes the retries), raise the comm-fault alarm for the HMI,
ask network 1 to re-initialise the port, and, if the program was running, set
the comm stop trigger and drop the active bit so that nothing stays "running"
on the PLC. The first good reply clears the count and the alarm; the drive must
then be initialised again (its own watchdog has stopped it meanwhile).
"""
from __future__ import annotations

from plc.ladder import ADD, CMP, MIN, NC, NO, R, S, Const, LadderNetwork, MOVE, Parallel, Rung
from plc.modbus_status import NO_RESPONSE, s7_hex

ERRORS_FOR_ALARM = 3


class CommSupervision(LadderNetwork):
    def __init__(self) -> None:
        super().__init__(15, "Communication supervision (inferred)", [
            Rung(NO("MB_DONE"), Parallel(MOVE(IN=0, OUT1="Comm_Error_Count"), R("Comm_Fault"), R("Stop_Comm")),
                 comment="a good reply clears the count and the alarm"),
            Rung(NO("MB_ERROR"), ADD(IN1="Comm_Error_Count", IN2=1, OUT="#count"),
                 MIN(IN1="#count", IN2=Const(32767, "Int max"), OUT="Comm_Error_Count"),
                 MOVE(IN="MB_STATUS", OUT1="Comm_Last_Status")),
            Rung(NO("MB_ERROR"),
                 Parallel(CMP("Comm_Error_Count", ">=", Const(ERRORS_FOR_ALARM, "errors")),
                          CMP("MB_STATUS", "==", Const(NO_RESPONSE, s7_hex(NO_RESPONSE)))),
                 NC("Comm_Fault"),
                 Parallel(S("Comm_Fault"), S("Comm_Reinit"), R("Drive_Bus_Standby"),
                          (NO("Program_Active"), S("Stop_Comm")), R("Program_Active")),
                 comment="the link is lost: alarm, re-initialise the port, stop a running program"),
        ], comment=__doc__)
