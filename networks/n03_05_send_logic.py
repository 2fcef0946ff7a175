"""Networks 3-5: the send logic.

A write loaded by network 16 (Write_Request with address, length and data)
waits until the read step in progress has finished (Bus_Owner back to 0), then:

- N3 puts MODE = write, the address and the data on the Modbus_Master and fires REQ
  (a loaded write is held back if a stop has been asked for since: the stop goes first);
- N4 on DONE clears the request and acknowledges what was written (a fault reset
  clears the drive-fault light);
- N5 on ERROR clears the request too; a failed stop is asked for again (unless the drive
  refused it as not in bus mode: switched to local, it refuses it for ever), a failed
  start drops the active bit and the motor-fan bit so nothing stays "running"
  that the drive refused, and a refusal as faulted (exception 04, STATUS
  16#8384) lights the drive-fault light. A speed or run write that fails while
  the drive runs (a step change, a second start) raises the write-fault stop
  trigger instead: the drive would go on at the old speed, so network 17 sends
  it the stop.
"""
from __future__ import annotations

from plc.ladder import CMP, NC, NO, R, S, Calc, Coil, Const, LadderNetwork, MOVE, Parallel, Rung
from plc.modbus_status import EXC_OTHER, s7_hex, status_of_exception

from networks.drive_map import FAULT_RESET, INIT, MANUAL, PRESET_BASE, RUN, SPEED, STOP, DriveMap

IDLE, READING, WRITING = 0, 1, 2
STATUS_DRIVE_FAULTED = EXC_OTHER
"""Modbus_Master STATUS for exception 04 and above: the drive's "faulted" refusal."""

KIND = {"INIT": INIT, "MANUAL": MANUAL, "SPEED": SPEED, "RUN": RUN, "STOP": STOP, "FAULT_RESET": FAULT_RESET}


def kind(name: str) -> Const:
    """A write kind as the drawing shows it."""
    return Const(KIND[name], name)


class SendWrite(LadderNetwork):
    def __init__(self) -> None:
        super().__init__(3, "Send: issue a loaded write when the bus is free", [
            Rung(NO("Req_Stop"), CMP("Write_Kind", "<>", kind("STOP")), Coil("#displaced"),
                 comment="a stop asked for meanwhile goes first: network 16 swaps it in for the loaded write"),
            Rung(NO("Write_Request"), NC("#displaced"), CMP("Bus_Owner", "==", Const(IDLE, "IDLE")), NC("MB_BUSY"),
                 Parallel(MOVE(IN=Const(1, "write"), OUT1="MB_MODE"),
                          MOVE(IN="Write_Addr", OUT1="MB_DATA_ADDR"),
                          MOVE(IN="Write_Len", OUT1="MB_DATA_LEN"),
                          MOVE(IN="Write_Data0", OUT1="MB_Data0"),
                          MOVE(IN="Write_Data1", OUT1="MB_Data1"),
                          S("MB_REQ"),
                          MOVE(IN=Const(WRITING, "WRITING"), OUT1="Bus_Owner"))),
        ], comment=__doc__)


def at_resolution(field):
    def acknowledge(NEW: float) -> float:
        """The preset as the drive now holds it: the new value at the register's resolution."""
        return field.decode(field.encode(NEW))
    return acknowledge


class WriteDone(LadderNetwork):
    def __init__(self, drive: DriveMap) -> None:
        self.has_fault_reset = drive.fault_reset is not None
        self.presets = drive.presets
        rungs = [
            Rung(CMP("Bus_Owner", "==", Const(WRITING, "WRITING")), NO("MB_DONE"), Coil("#done"),
                 Parallel(R("Write_Request"), MOVE(IN=Const(IDLE, "IDLE"), OUT1="Bus_Owner"),
                          MOVE(IN="Write_Kind", OUT1="#kind"))),
        ]
        rungs += [
            Rung(NO("#done"), CMP("#kind", "==", kind("RUN")), S("Run_Commanded"),
                 comment="the drive runs on the program's command"),
            Rung(NO("#done"), Parallel(CMP("#kind", "==", kind("STOP")), CMP("#kind", "==", kind("MANUAL"))),
                 R("Run_Commanded"), comment="stopped, or handed back to its knob"),
        ]
        if self.has_fault_reset:
            rungs.append(Rung(NO("#done"), CMP("#kind", "==", kind("INIT")), S("Req_Fault_Reset"),
                              comment="initialising also clears a drive fault (e.g. after a comm loss)"))
        cleared = [CMP("#kind", "==", kind("FAULT_RESET"))]
        if not self.has_fault_reset:
            cleared.append(CMP("#kind", "==", kind("INIT")))
        rungs.append(Rung(NO("#done"), Parallel(*cleared) if len(cleared) > 1 else cleared[0], R("Drive_Fault")))
        for k, param in enumerate(self.presets, start=1):
            if param is not None:
                rungs.append(Rung(NO("#done"), CMP("#kind", "==", Const(PRESET_BASE + k, f"PRESET{k}")),
                                  Calc(f"Acknowledge_{k}", at_resolution(param.field), {"NEW": f"Preset{k}_Hz_New"},
                                       {"OUT": f"Preset{k}_Hz"}),
                                  comment=f"preset {k}: the current value is what the drive now holds"))
        super().__init__(4, "Send: write done", rungs, comment=__doc__)


class WriteFailed(LadderNetwork):
    def __init__(self, not_in_bus: int = status_of_exception(1)) -> None:
        """`not_in_bus`: the STATUS of the drive's refusal outside bus mode (exception 01 for the shipped profiles)."""
        super().__init__(5, "Send: write failed", [
            Rung(CMP("Bus_Owner", "==", Const(WRITING, "WRITING")), NO("MB_ERROR"), Coil("#failed"),
                 Parallel(R("Write_Request"), MOVE(IN=Const(IDLE, "IDLE"), OUT1="Bus_Owner"),
                          MOVE(IN="Write_Kind", OUT1="#kind"))),
            Rung(NO("#failed"), CMP("#kind", "==", kind("STOP")), Coil("#stop_failed"),
                 CMP("MB_STATUS", "==", Const(not_in_bus, s7_hex(not_in_bus))), Coil("#stop_refused"),
                 R("Run_Commanded"),
                 comment="a stop refused because the drive is not in bus mode (switched to local) is not asked "
                         "again, and the drive no longer runs on the program's command"),
            Rung(NO("#stop_failed"), NC("#stop_refused"), S("Req_Stop"), comment="a stop lost on the line is asked again"),
            Rung(NO("#failed"), Parallel(CMP("#kind", "==", kind("SPEED")), CMP("#kind", "==", kind("RUN"))),
                 Parallel(R("Program_Active"), R("Motor_Fan"), R("Req_Run"),
                          (NO("Run_Commanded"), S("Stop_Write_Fault")),
                          (NC("Run_Commanded"), S("Start_Refused"))),
                 comment="a refused start: nothing stays running (network 22 closed the motor fan for it); "
                         "a failed write to a running drive: network 17 stops it"),
            Rung(NO("#failed"), CMP("MB_STATUS", "==", Const(STATUS_DRIVE_FAULTED, s7_hex(STATUS_DRIVE_FAULTED))), S("Drive_Fault"),
                 comment="exception 04: the drive is faulted"),
        ], comment=__doc__)
