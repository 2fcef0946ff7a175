"""Networks 6-14: the receive cycle, one drive parameter per network.

In normal operation the PLC cycles through these nine networks, each reading one
parameter (mode, command, output frequency, setpoint, current, power, power
factor, rotor speed, operating time; the choice of the nine is ours, SPEC §2),
so the drive's values on the HMI stay fresh. A step may start only when the bus
is free and no write is waiting: writes go first, but never cut a read short.
"""
from __future__ import annotations

from plc.program import Network

from networks.drive_map import DriveMap, Param
from networks.legacy.n03_05_send_logic import IDLE, READING

STEPS = 9


class ReadParameter(Network):
    """Read step `step` (0-8) of the cycle: network 6 + step."""

    def __init__(self, step: int, tag: str, param: Param, mode_bus: int) -> None:
        self.step = step
        self.number = 6 + step
        self.title = f"Receive: {tag}"
        self.tag = tag
        self.param = param
        self.mode_bus = mode_bus
        self.buffer = [f"MB_Data{i}" for i in range(param.words)]

    def run(self, s) -> None:
        if s["Read_Step"] != self.step:
            return
        owner = s["Bus_Owner"]
        if owner == IDLE and not s["Write_Request"] and not s["Write_Pending"] and not s["MB_BUSY"]:
            s["MB_MODE"] = 0
            s["MB_DATA_ADDR"] = self.param.data_addr
            s["MB_DATA_LEN"] = self.param.words
            s["MB_REQ"] = True
            s["Bus_Owner"] = READING
        elif owner == READING and (s["MB_DONE"] or s["MB_ERROR"]):
            if s["MB_DONE"]:
                value = self.param.field.decode([s[b] for b in self.buffer])
                s[self.tag] = round(value) if self.tag in ("Drive_Mode", "Drive_Command") else value
                if self.tag == "Drive_Mode":
                    s["Drive_Bus_Standby"] = round(value) == self.mode_bus
            s["Bus_Owner"] = IDLE
            s["Read_Step"] = (self.step + 1) % STEPS


def receive_cycle(drive: DriveMap) -> list[ReadParameter]:
    return [ReadParameter(i, tag, param, drive.mode_bus) for i, (tag, param) in enumerate(drive.reads)]
