"""Networks 6-14: the receive cycle, one drive parameter per network.

In normal operation the PLC cycles through these nine networks, each reading one
parameter (mode, command, output frequency, setpoint, current, power, power
factor, rotor speed, operating time; the choice of the nine is ours, SPEC §2),
so the drive's values on the HMI stay fresh. A step may start only when the bus
is free and no write is waiting: writes go first, but never cut a read short.
"""
from __future__ import annotations

from plc.ladder import CMP, NC, NO, S, Calc, Coil, Const, LadderNetwork, MOVE, Parallel, Rung

from networks.drive_map import DriveMap, Param
from networks.n03_05_send_logic import IDLE, READING

STEPS = 9
WHOLE = ("Drive_Mode", "Drive_Command")
"""Parameters that are numbers, not measurements: rounded to whole values."""


def decoder(param: Param, tag: str, mode_bus: int):
    """The SCL box of a read: the register words as the drive's value (and, for the mode, bus standby)."""
    field = param.field

    def decode(**words: int):
        value = field.decode(list(words.values()))
        if tag == "Drive_Mode":
            return {"OUT": round(value), "STANDBY": round(value) == mode_bus}
        return round(value) if tag in WHOLE else value

    decode.__doc__ = (f"{tag} from {param.words} register word(s) at {param.data_addr}: "
                      f"{'rounded; ' if tag in WHOLE else ''}"
                      f"{'bus standby when it is the bus mode' if tag == 'Drive_Mode' else 'scaled as the profile says'}")
    return decode


class ReadParameter(LadderNetwork):
    """Read step `step` (0-8) of the cycle: network 6 + step."""

    def __init__(self, step: int, tag: str, param: Param, mode_bus: int) -> None:
        self.step, self.tag, self.param, self.mode_bus = step, tag, param, mode_bus
        words = {f"W{i}": f"MB_Data{i}" for i in range(param.words)}
        outputs = {"OUT": tag, "STANDBY": "Drive_Bus_Standby"} if tag == "Drive_Mode" else {"OUT": tag}
        super().__init__(6 + step, f"Receive: {tag}", [
            Rung(CMP("Read_Step", "==", Const(step, "step")), Coil("#mine"), MOVE(IN="Bus_Owner", OUT1="#owner"),
                 comment="this network's turn in the read cycle"),
            Rung(NO("#mine"), CMP("#owner", "==", Const(IDLE, "IDLE")), NC("Write_Request"), NC("Write_Pending"),
                 NC("MB_BUSY"),
                 Parallel(MOVE(IN=Const(0, "read"), OUT1="MB_MODE"),
                          MOVE(IN=Const(param.data_addr, tag), OUT1="MB_DATA_ADDR"),
                          MOVE(IN=Const(param.words, "words"), OUT1="MB_DATA_LEN"),
                          S("MB_REQ"),
                          MOVE(IN=Const(READING, "READING"), OUT1="Bus_Owner")),
                 comment="start the read when the bus is free and no write waits"),
            Rung(NO("#mine"), CMP("#owner", "==", Const(READING, "READING")), Parallel(NO("MB_DONE"), NO("MB_ERROR")),
                 Coil("#ended")),
            Rung(NO("#ended"), NO("MB_DONE"), Calc(f"Decode_{tag}", decoder(param, tag, mode_bus), words, outputs)),
            Rung(NO("#ended"), Parallel(MOVE(IN=Const(IDLE, "IDLE"), OUT1="Bus_Owner"),
                                        MOVE(IN=Const((step + 1) % STEPS, "next"), OUT1="Read_Step")),
                 comment="the bus is free again; the next parameter's turn"),
        ], comment=__doc__)


def receive_cycle(drive: DriveMap) -> list[ReadParameter]:
    return [ReadParameter(i, tag, param, drive.mode_bus) for i, (tag, param) in enumerate(drive.reads)]
