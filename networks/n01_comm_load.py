"""Network 1: configure the serial port (Modbus_Comm_Load).

RS232 to the drive at 9600 Bd, no parity, as the drive is set. REQ is the first
call after start-up (#Initial_Call), or a re-initialisation that network 15
asks for after a communication loss.
"""
from __future__ import annotations

from plc.ladder import NO, R, Const, LadderNetwork, MOVE, Modbus_Comm_Load, Coil, Parallel, Rung
from plc.modbus import Modbus_Comm_Load as CommLoadBlock, Port

BAUD = 9600
PARITY = 0  # none


class CommLoad(LadderNetwork):
    def __init__(self, port: Port) -> None:
        self.comm_load = CommLoadBlock(port)
        super().__init__(1, "Configure the communication port", [
            Rung(Parallel(NO("#Initial_Call"), NO("Comm_Reinit")), Coil("MB_Comm_Req"),
                 comment="REQ on the first scan, or when network 15 asks for a re-initialisation"),
            Rung(Modbus_Comm_Load("Comm_Load", self.comm_load, lambda: CommLoadBlock(Port()),
                                  REQ="MB_Comm_Req", PORT=1, BAUD=Const(BAUD, "Bd"), PARITY=Const(PARITY, "none"),
                                  DONE="MB_Comm_Done", ERROR="MB_Comm_Error")),
            Rung(Parallel(NO("#Comm_Load.DONE"), NO("#Comm_Load.ERROR")),
                 MOVE(IN="#Comm_Load.STATUS", OUT1="MB_Comm_Status"), comment="STATUS is valid with DONE or ERROR"),
            Rung(R("Comm_Reinit")),
        ], comment=__doc__)
