"""Network 16: the write commands, from HMI buttons and from the cyclic program.

Buttons (each on its rising edge):
- Initiering: MODE = bus ("bus standby"); on success network 4 also resets a drive fault;
- Program / Manuell: choose PLC program control, or hand the drive back to its knob (MODE = local);
- Start (program control only, and not while a temperature, thermocouple or comm
  stop trigger stands): select the active step's preset, then run;
- Ändra k on the velocity screen: write preset k's new frequency.

The cyclic program: while the program is active and the step counter (network 19)
has reached the step's rotations, go to the next step (after the last step, the
next pass of the list), trigger network 19 to restart its count, and write the
new step's speed, the same way the buttons do.

Each command sets a request bit. When no write is loaded, the most urgent
request is loaded for networks 3-5: stop, initialise, fault reset, manual,
speed, run, presets 1-7. The fault reset is part of initialising, so it goes
out before any speed or run, however close together the buttons were pressed:
a drive with a latched fault refuses a run. A stop also displaces a loaded
write that has not gone out yet; a displaced start or step speed is dropped, not
put back, so no run follows the stop.
"""
from __future__ import annotations

from plc.instructions import R_TRIG
from plc.program import Network

from networks.drive_map import FAULT_RESET, INIT, MANUAL, PRESET_BASE, RUN, SPEED, STOP, DriveMap, Param
from networks.legacy.n03_05_send_logic import WRITING

PRIORITY = ("Req_Stop", "Req_Init", "Req_Fault_Reset", "Req_Manual", "Req_Speed", "Req_Run",
            *(f"Req_Preset{k}" for k in range(1, 8)))


class WriteCommands(Network):
    number = 16
    title = "Write commands: buttons and the cyclic program"

    def __init__(self, drive: DriveMap) -> None:
        self.drive = drive
        self.edges = {b: R_TRIG() for b in ("Init_Button", "Program_Button", "Manual_Button", "Start_Button",
                                            *(f"Preset{k}_Write" for k in range(1, 8)))}
        self.kinds = {"Req_Stop": STOP, "Req_Init": INIT, "Req_Manual": MANUAL, "Req_Speed": SPEED,
                      "Req_Run": RUN, "Req_Fault_Reset": FAULT_RESET,
                      **{f"Req_Preset{k}": PRESET_BASE + k for k in range(1, 8)}}
        self.by_kind = {v: k for k, v in self.kinds.items()}

    def run(self, s) -> None:
        # Load first: a request set further down waits for the next scan, after
        # networks 18-20 have brought the counters and the step up to date.
        self.load_write(s)
        self.buttons(s)
        self.cyclic_program(s)
        s["Write_Pending"] = any(s[req] for req in PRIORITY)

    def pressed(self, s, button: str) -> bool:
        return self.edges[button](s, CLK=s[button])

    def buttons(self, s) -> None:
        if self.pressed(s, "Init_Button"):
            s["Req_Init"] = True
        if self.pressed(s, "Program_Button"):
            s["Program_Mode"], s["Manual_Mode"] = True, False
        if self.pressed(s, "Manual_Button"):
            s["Program_Mode"], s["Manual_Mode"] = False, True
            s["Program_Active"] = False
            s["Req_Manual"] = True
        if self.pressed(s, "Start_Button") and s["Program_Mode"]:
            s["Start_Refused"] = False
            s["Stop_Write_Fault"] = False
            blocked = s["Stop_Temperature"] or s["Stop_TC_Fault"] or s["Comm_Fault"]
            if blocked:
                s["Start_Refused"] = True
            else:
                if s["Step_Number"] == 0:
                    s["Step_Number"], s["Cycle_Number"] = 1, 1
                    s["Step_Trigger"] = True
                s["Req_Speed"] = True
                s["Req_Run"] = True
        for k in range(1, 8):
            if self.pressed(s, f"Preset{k}_Write"):
                s[f"Req_Preset{k}"] = True

    def cyclic_program(self, s) -> None:
        if not s["Program_Active"] or s["Step_Number"] == 0:
            return
        if s["Step_Rotations"] < s[f"Step{s['Step_Number']}_Rotations"]:
            return
        step, cycle = s["Step_Number"] + 1, s["Cycle_Number"]
        if step > s["Steps_In_Program"]:
            if cycle >= s["Cycles_In_Program"]:
                return  # last step of the last pass: run on until the count limit (network 21)
            step, cycle = 1, cycle + 1
        s["Step_Number"], s["Cycle_Number"] = step, cycle
        s["Step_Trigger"] = True
        s["Req_Speed"] = True

    def load_write(self, s) -> None:
        if s["Write_Request"]:
            loaded = s["Write_Kind"]
            if not (s["Req_Stop"] and loaded != STOP and s["Bus_Owner"] != WRITING):
                return
            if loaded not in (SPEED, RUN):  # the stop cancels a start or a step's speed
                s[self.by_kind[loaded]] = True  # give the displaced write back its request
        for req in PRIORITY:
            if s[req]:
                s[req] = False
                if self.load(s, self.kinds[req]):
                    return

    def load(self, s, kind: int) -> bool:
        """Put the write of `kind` in Write_Addr/Len/Data; False if this drive has no such parameter."""
        d = self.drive
        if kind == STOP:
            param, value = d.command, d.stop_value
        elif kind == RUN:
            param, value = d.command, d.run_value
        elif kind == INIT:
            param, value = d.mode, d.mode_bus
        elif kind == MANUAL:
            param, value = d.mode, d.mode_local
        elif kind == FAULT_RESET:
            param, value = d.fault_reset, d.fault_reset_value
        elif kind == SPEED:
            preset = s[f"Step{max(s['Step_Number'], 1)}_Preset"]
            if d.preset_select is not None:
                param, value = d.preset_select, preset
            else:
                param, value = d.setpoint_hz, s[f"Preset{preset}_Hz"]
        else:
            k = kind - PRESET_BASE
            param, value = d.presets[k - 1], s[f"Preset{k}_Hz_New"]
        if param is None:
            return False
        self.put(s, param, value, kind)
        return True

    @staticmethod
    def put(s, param: Param, value: float, kind: int) -> None:
        words = param.field.encode(value)
        s["Write_Addr"] = param.data_addr
        s["Write_Len"] = len(words)
        s["Write_Data0"] = words[0]
        s["Write_Data1"] = words[1] if len(words) > 1 else 0
        s["Write_Kind"] = kind
        s["Write_Request"] = True
