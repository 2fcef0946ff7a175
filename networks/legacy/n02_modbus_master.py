"""Network 2: the one Modbus_Master call. All traffic with the drive goes through it.

Networks 3-14 set MODE, DATA_ADDR, DATA_LEN and the buffer behind DATA_PTR, and
set MB_REQ; this network fires the request on its rising edge and then drops
MB_REQ again, so the next request gives a fresh edge.
"""
from __future__ import annotations

from plc.modbus import Modbus_Master, Port
from plc.program import Network

DATA_PTR = "%MW320"
"""MB_Data0.. : the buffer reads land in and writes are taken from."""


class ModbusMaster(Network):
    number = 2
    title = "Modbus master"

    def __init__(self, port: Port, slave_id: int = 1) -> None:
        self.master = Modbus_Master(port)
        self.slave_id = slave_id

    def run(self, s) -> None:
        m = self.master(s, REQ=s["MB_REQ"], MB_ADDR=self.slave_id, MODE=s["MB_MODE"],
                        DATA_ADDR=s["MB_DATA_ADDR"], DATA_LEN=s["MB_DATA_LEN"], DATA_PTR=DATA_PTR)
        s["MB_DONE"] = m.DONE
        s["MB_BUSY"] = m.BUSY
        s["MB_ERROR"] = m.ERROR
        if m.ERROR:
            s["MB_STATUS"] = m.STATUS
        s["MB_REQ"] = False
