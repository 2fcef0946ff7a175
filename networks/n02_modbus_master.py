"""Network 2: the one Modbus_Master call. All traffic with the drive goes through it.

Networks 3-14 set MODE, DATA_ADDR, DATA_LEN and the buffer behind DATA_PTR, and
set MB_REQ; this network fires the request on its rising edge and then drops
MB_REQ again, so the next request gives a fresh edge.
"""
from __future__ import annotations

from plc.ladder import NO, R, Const, LadderNetwork, MOVE, Modbus_Master, Rung
from plc.modbus import Modbus_Master as MasterBlock, Port

DATA_PTR = "%MW320"
"""MB_Data0.. : the buffer reads land in and writes are taken from."""


class ModbusMaster(LadderNetwork):
    def __init__(self, port: Port, slave_id: int = 1) -> None:
        self.master = MasterBlock(port)
        self.slave_id = slave_id
        super().__init__(2, "Modbus master", [
            Rung(Modbus_Master("Master", self.master, lambda: MasterBlock(Port()),
                               REQ="MB_REQ", MB_ADDR=Const(slave_id, "drive"), MODE="MB_MODE",
                               DATA_ADDR="MB_DATA_ADDR", DATA_LEN="MB_DATA_LEN", DATA_PTR=Const(DATA_PTR, "MB_Data0"),
                               DONE="MB_DONE", BUSY="MB_BUSY", ERROR="MB_ERROR")),
            Rung(NO("#Master.ERROR"), MOVE(IN="#Master.STATUS", OUT1="MB_STATUS"), comment="STATUS is valid with ERROR"),
            Rung(R("MB_REQ"), comment="a fresh edge for the next request"),
        ], comment=__doc__)
