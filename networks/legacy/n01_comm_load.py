"""Network 1: configure the serial port (Modbus_Comm_Load).

RS232 to the drive at 9600 Bd, no parity, as the drive is set. REQ is the first
call after start-up (#Initial_Call), or a re-initialisation that network 15
asks for after a communication loss.
"""
from __future__ import annotations

from plc.modbus import Modbus_Comm_Load, Port
from plc.program import Network

BAUD = 9600
PARITY = 0  # none


class CommLoad(Network):
    number = 1
    title = "Configure the communication port"

    def __init__(self, port: Port) -> None:
        self.comm_load = Modbus_Comm_Load(port)

    def run(self, s) -> None:
        s["MB_Comm_Req"] = s.initial_call or s["Comm_Reinit"]
        c = self.comm_load(s, REQ=s["MB_Comm_Req"], PORT=1, BAUD=BAUD, PARITY=PARITY)
        s["MB_Comm_Done"] = c.DONE
        s["MB_Comm_Error"] = c.ERROR
        if c.DONE or c.ERROR:
            s["MB_Comm_Status"] = c.STATUS
        s["Comm_Reinit"] = False
