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

from plc.ladder import (
    ADD, CMP, MAX, NC, NO, P, R, S, Calc, Coil, Const, Indexed, LadderNetwork, MOVE, Parallel, Rung,
)

from networks.drive_map import FAULT_RESET, INIT, MANUAL, PRESET_BASE, RUN, SPEED, STOP, DriveMap, Param
from networks.n03_05_send_logic import WRITING

PRIORITY = ("Req_Stop", "Req_Init", "Req_Fault_Reset", "Req_Manual", "Req_Speed", "Req_Run",
            *(f"Req_Preset{k}" for k in range(1, 8)))
KINDS = {"Req_Stop": STOP, "Req_Init": INIT, "Req_Manual": MANUAL, "Req_Speed": SPEED, "Req_Run": RUN,
         "Req_Fault_Reset": FAULT_RESET, **{f"Req_Preset{k}": PRESET_BASE + k for k in range(1, 8)}}
BUTTONS = ("Init_Button", "Program_Button", "Manual_Button", "Start_Button", *(f"Preset{k}_Write" for k in range(1, 8)))


def encoder(param: Param):
    def encode(VALUE: float) -> dict:
        """The value as the register's words (scale and width from the drive profile)."""
        words = param.field.encode(VALUE)
        return {"W0": words[0], "W1": words[1] if len(words) > 1 else 0}
    return encode


def load(kind: int, param: Param, value=None) -> list:
    """The boxes that load one write for networks 3-5: address, length, data, kind, request.

    `value` None: a constant known from the profile; else the operand whose value is encoded.
    """
    boxes = [MOVE(IN=Const(param.data_addr, "DATA_ADDR"), OUT1="Write_Addr"),
             MOVE(IN=Const(param.words, "words"), OUT1="Write_Len")]
    if isinstance(value, (int, float)):
        words = param.field.encode(value)
        boxes += [MOVE(IN=Const(words[0], "data"), OUT1="Write_Data0"),
                  MOVE(IN=Const(words[1] if len(words) > 1 else 0, "data"), OUT1="Write_Data1")]
    else:
        boxes.append(Calc(f"Encode_{kind}", encoder(param), {"VALUE": value}, {"W0": "Write_Data0", "W1": "Write_Data1"}))
    boxes += [MOVE(IN=Const(kind, "kind"), OUT1="Write_Kind"), S("Write_Request"), S("#loaded")]
    return boxes


class WriteCommands(LadderNetwork):
    def __init__(self, drive: DriveMap) -> None:
        self.drive = drive
        super().__init__(16, "Write commands: buttons and the cyclic program",
                         [*self.load_write(), *self.buttons(), *self.cyclic_program(),
                          Rung(Parallel(*(NO(req) for req in PRIORITY)), Coil("Write_Pending"),
                               comment="a request is waiting: networks 6-14 start no read")],
                         comment=__doc__)

    def load_write(self) -> list[Rung]:
        """First rungs: load the most urgent request, so one set further down waits for the next scan,
        after networks 18-20 have brought the counters and the step up to date."""
        by_kind = {v: k for k, v in KINDS.items()}
        rungs = [
            Rung(NO("Write_Request"), MOVE(IN="Write_Kind", OUT1="#kind"),
                 Parallel(NC("Req_Stop"), CMP("#kind", "==", Const(STOP, "STOP")),
                          CMP("Bus_Owner", "==", Const(WRITING, "WRITING"))), Coil("#loaded"),
                 comment="a loaded write stays, unless a stop came since and the write has not gone out"),
            Rung(NO("Write_Request"), NC("#loaded"),
                 Parallel(*((CMP("#kind", "==", Const(kind, "kind")), S(req))
                            for kind, req in sorted(by_kind.items()) if kind not in (STOP, SPEED, RUN))),
                 comment="the displaced write gets its request back; a start or a step's speed does not: "
                         "the stop cancels it"),
        ]
        d = self.drive
        preset_select = d.preset_select
        for req in PRIORITY:
            kind = KINDS[req]
            if kind == STOP:
                boxes = load(kind, d.command, d.stop_value)
            elif kind == RUN:
                boxes = load(kind, d.command, d.run_value)
            elif kind == INIT:
                boxes = load(kind, d.mode, d.mode_bus)
            elif kind == MANUAL:
                boxes = load(kind, d.mode, d.mode_local)
            elif kind == FAULT_RESET:
                boxes = load(kind, d.fault_reset, d.fault_reset_value) if d.fault_reset is not None else []
            elif kind == SPEED:
                step = [MAX(IN1="Step_Number", IN2=1, OUT="#step"),
                        MOVE(IN=Indexed("Step{}_Preset", "#step"), OUT1="#preset")]
                if preset_select is not None:
                    boxes = step + load(kind, preset_select, "#preset")
                elif d.setpoint_hz is not None:
                    boxes = step + load(kind, d.setpoint_hz, Indexed("Preset{}_Hz", "#preset"))
                else:
                    boxes = []
            else:
                param = d.presets[kind - PRESET_BASE - 1]
                boxes = load(kind, param, f"Preset{kind - PRESET_BASE}_Hz_New") if param is not None else []
            rungs.append(Rung(NC("#loaded"), NO(req), R(req), *boxes,
                              comment=f"{req[4:].replace('_', ' ').lower()}"
                                      + ("" if boxes else ": this drive has no register for it")))
        return rungs

    def buttons(self) -> list[Rung]:
        edge = {b: P(b, f"#{b}_M") for b in BUTTONS}
        rungs = [
            Rung(edge["Init_Button"], S("Req_Init"), comment="Initiering: bus mode"),
            Rung(edge["Program_Button"], Parallel(S("Program_Mode"), R("Manual_Mode")), comment="program control"),
            Rung(edge["Manual_Button"], Parallel(R("Program_Mode"), S("Manual_Mode"), R("Program_Active"),
                                                 S("Req_Manual")), comment="manual: the knob runs the drive"),
            Rung(edge["Start_Button"], NO("Program_Mode"), Coil("#start"), R("Start_Refused"), R("Stop_Write_Fault")),
            Rung(NO("#start"), Parallel(NO("Stop_Temperature"), NO("Stop_TC_Fault"), NO("Comm_Fault")), Coil("#blocked"),
                 S("Start_Refused"), comment="no start while a temperature, thermocouple or comm stop stands"),
            Rung(NO("#start"), NC("#blocked"),
                 Parallel((CMP("Step_Number", "==", 0), MOVE(IN=1, OUT1="Step_Number"), MOVE(IN=1, OUT1="Cycle_Number"),
                           S("Step_Trigger")), S("Req_Speed"), S("Req_Run")),
                 comment="start: the step's speed, then run (from step 1 if none is active)"),
        ]
        for k in range(1, 8):
            rungs.append(Rung(edge[f"Preset{k}_Write"], S(f"Req_Preset{k}"), comment=f"Ändra {k}"))
        return rungs

    def cyclic_program(self) -> list[Rung]:
        return [
            Rung(NO("Program_Active"), CMP("Step_Number", "<>", 0),
                 CMP("Step_Rotations", ">=", Indexed("Step{}_Rotations", "Step_Number")),
                 ADD(IN1="Step_Number", IN2=1, OUT="#next_step"), MOVE(IN="Cycle_Number", OUT1="#next_cycle"),
                 Coil("#advance"), comment="cyclic program: the step has its rotations"),
            Rung(NO("#advance"), CMP("#next_step", ">", "Steps_In_Program"),
                 Parallel((CMP("#next_cycle", ">=", "Cycles_In_Program"), R("#advance")),
                          (CMP("#next_cycle", "<", "Cycles_In_Program"), MOVE(IN=1, OUT1="#next_step"),
                           ADD(IN1="#next_cycle", IN2=1, OUT="#next_cycle"))),
                 comment="after the last step: the next pass, or run on to the count limit after the last pass"),
            Rung(NO("#advance"), Parallel(MOVE(IN="#next_step", OUT1="Step_Number"),
                                          MOVE(IN="#next_cycle", OUT1="Cycle_Number"), S("Step_Trigger"),
                                          S("Req_Speed"))),
        ]
