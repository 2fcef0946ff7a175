"""Networks 3-5: the send logic.

A write loaded by network 16 (Write_Request with address, length and data)
waits until the read step in progress has finished (Bus_Owner back to 0), then:

- N3 puts MODE = write, the address and the data on the Modbus_Master and fires REQ
  (a loaded write is held back if a stop has been asked for since: the stop goes first);
- N4 on DONE clears the request and acknowledges what was written (a fault reset
  clears the drive-fault light);
- N5 on ERROR clears the request too; a failed stop is asked for again, a failed
  start drops the active bit and the motor-fan bit so nothing stays "running"
  that the drive refused, and a refusal as faulted (exception 04, STATUS
  16#8384) lights the drive-fault light.
"""
from __future__ import annotations

from plc.program import Network

from networks.drive_map import FAULT_RESET, INIT, MANUAL, PRESET_BASE, RUN, SPEED, STOP, DriveMap

IDLE, READING, WRITING = 0, 1, 2
STATUS_DRIVE_FAULTED = 0x8384
"""Modbus_Master STATUS for exception 04 and above: the drive's "faulted" refusal."""


class SendWrite(Network):
    number = 3
    title = "Send: issue a loaded write when the bus is free"

    def run(self, s) -> None:
        # A stop asked for meanwhile goes first: network 16 swaps it in for the loaded write.
        displaced = s["Req_Stop"] and s["Write_Kind"] != STOP
        if s["Write_Request"] and not displaced and s["Bus_Owner"] == IDLE and not s["MB_BUSY"]:
            s["MB_MODE"] = 1
            s["MB_DATA_ADDR"] = s["Write_Addr"]
            s["MB_DATA_LEN"] = s["Write_Len"]
            s["MB_Data0"] = s["Write_Data0"]
            s["MB_Data1"] = s["Write_Data1"]
            s["MB_REQ"] = True
            s["Bus_Owner"] = WRITING


class WriteDone(Network):
    number = 4
    title = "Send: write done"

    def __init__(self, drive: DriveMap) -> None:
        self.has_fault_reset = drive.fault_reset is not None
        self.presets = drive.presets

    def run(self, s) -> None:
        if s["Bus_Owner"] == WRITING and s["MB_DONE"]:
            s["Write_Request"] = False
            s["Bus_Owner"] = IDLE
            kind = s["Write_Kind"]
            if kind == RUN:
                s["Run_Commanded"] = True
            elif kind in (STOP, MANUAL):
                s["Run_Commanded"] = False  # stopped, or handed back to its knob
            if kind == INIT and self.has_fault_reset:
                s["Req_Fault_Reset"] = True  # initialising also clears a drive fault (e.g. comm loss)
            if kind == FAULT_RESET or (kind == INIT and not self.has_fault_reset):
                s["Drive_Fault"] = False
            elif kind > PRESET_BASE:
                k = kind - PRESET_BASE
                field = self.presets[k - 1].field
                # The current value is what the drive now holds: the new one at the register's resolution.
                s[f"Preset{k}_Hz"] = field.decode(field.encode(s[f"Preset{k}_Hz_New"]))


class WriteFailed(Network):
    number = 5
    title = "Send: write failed"

    def run(self, s) -> None:
        if s["Bus_Owner"] == WRITING and s["MB_ERROR"]:
            s["Write_Request"] = False
            s["Bus_Owner"] = IDLE
            kind = s["Write_Kind"]
            if kind == STOP:
                s["Req_Stop"] = True
            elif kind in (SPEED, RUN):
                s["Program_Active"] = False
                s["Motor_Fan"] = False  # network 22 closed it for a start that did not happen
                s["Req_Run"] = False
                if s["Run_Commanded"]:
                    s["Stop_Write_Fault"] = True  # the drive would run on at the old speed: network 17 stops it
                else:
                    s["Start_Refused"] = True
            if s["MB_STATUS"] == STATUS_DRIVE_FAULTED:
                s["Drive_Fault"] = True
