"""Network 15 (INFERRED; the thesis does not describe it): communication supervision.

Counts consecutive Modbus errors. Three in a row, or one "no response" (16#80C8,
which already includes the retries), raise the comm-fault alarm for the HMI,
ask network 1 to re-initialise the port, and, if the program was running, set
the comm stop trigger and drop the active bit so that nothing stays "running"
on the PLC. The first good reply clears the count and the alarm; the drive must
then be initialised again (its own watchdog has stopped it meanwhile).
"""
from __future__ import annotations

from plc.modbus_link import NO_RESPONSE
from plc.program import Network

ERRORS_FOR_ALARM = 3


class CommSupervision(Network):
    number = 15
    title = "Communication supervision (inferred)"

    def run(self, s) -> None:
        if s["MB_DONE"]:
            s["Comm_Error_Count"] = 0
            s["Comm_Fault"] = False
            s["Stop_Comm"] = False
        if s["MB_ERROR"]:
            s["Comm_Error_Count"] = min(s["Comm_Error_Count"] + 1, 32767)
            s["Comm_Last_Status"] = s["MB_STATUS"]
            lost = s["Comm_Error_Count"] >= ERRORS_FOR_ALARM or s["MB_STATUS"] == NO_RESPONSE
            if lost and not s["Comm_Fault"]:
                s["Comm_Fault"] = True
                s["Comm_Reinit"] = True
                s["Drive_Bus_Standby"] = False
                if s["Program_Active"]:
                    s["Stop_Comm"] = True
                s["Program_Active"] = False
