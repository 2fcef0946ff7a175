"""Oracles written for the mutation run (docs/program.md, "Mutation testing").

Each test pins behaviour that a surviving mutant of the ladder code (the
compiler, the elements, the network declarations) showed unpinned. The expected
values come from the instructions' definitions (IEC 61131-3 / the S7-1200
system manual) and the thesis, written out here by hand, never from the code's
own constants or from the interpreter the compiler is otherwise checked against.
"""
from __future__ import annotations

import pytest

from plc.clock import VirtualClock
from plc.cpu import CPU
from plc.io import MemoryIO, NullIO
from plc.ladder import N, NC, NCoil, NO, NOT, P, PCoil, Coil, LadderNetwork, Parallel, R, Rung, S
from plc.program import Program
from plc.tags import Tag, TagTable


def table() -> TagTable:
    t = [Tag(name=f"X{i}", address=f"%I0.{i}", type="Bool") for i in range(4)]
    t += [Tag(name=f"Y{i}", address=f"%Q0.{i}", type="Bool") for i in range(8)]
    t += [Tag(name=f"M{i}", address=f"%M10.{i}", type="Bool") for i in range(4)]   # %MB0, %MB1: clock and system memory
    return TagTable(t, file="<mutant oracles>")


def scans(rungs, inputs):
    """Run `rungs` as network 1, one scan per input byte; the Q byte after each scan."""
    io = MemoryIO()
    cpu = CPU(Program([LadderNetwork(1, "oracle", rungs)]), table(), io, VirtualClock(10_000_000))
    cpu.startup()
    out = []
    for bits in inputs:
        io.inputs[0] = bits
        cpu.scan()
        out.append(cpu.memory.areas["Q"][0])
    return out


class Bench:
    """Networks alone on a CPU with the program's tags: `scan(**tags)` sets the tags, then scans."""

    def __init__(self, tags, *networks) -> None:
        self.cpu = CPU(Program(networks), tags, NullIO(), VirtualClock(10_000_000))
        self.cpu.startup()

    def scan(self, **inputs) -> "Bench":
        for tag, value in inputs.items():
            self.cpu.modify(tag, value)
        self.cpu.scan()
        return self

    def __getitem__(self, tag: str):
        return self.cpu.read(tag)


# Typed from the tag table's descriptions and the Modbus_Master manual, not imported.
INIT, MANUAL, SPEED, RUN, STOP, FAULT_RESET, PRESET1 = 1, 2, 3, 4, 5, 6, 11
WRITING = 2
NO_RESPONSE, DRIVE_FAULTED, ILLEGAL_ADDRESS = 0x80C8, 0x8384, 0x8382


def bit(x: int, i: int) -> bool:
    return bool(x >> i & 1)


SEQ = [0b00, 0b01, 0b11, 0b10, 0b00, 0b11, 0b01, 0b00, 0b10, 0b11]


def test_contacts_coils_and_parallel_branches_follow_their_truth_tables():
    q = scans([
        Rung(NO("X0"), NC("X1"), Coil("Y0")),                      # X0 AND NOT X1
        Rung(Parallel(NO("X0"), NO("X1")), Coil("Y1")),            # X0 OR X1
        Rung(NO("X0"), NOT(), Coil("Y2")),                         # NOT X0
        Rung(Parallel((NO("X0"), NOT()), NO("X1")), Coil("Y3")),   # (NOT X0) OR X1
        Rung(NO("X1"), S("Y4")), Rung(NO("X0"), NC("X1"), R("Y4")),  # set on X1, reset on X0 alone
    ], SEQ)
    y4 = False
    for x, out in zip(SEQ, q):
        x0, x1 = bit(x, 0), bit(x, 1)
        y4 = True if x1 else False if x0 else y4
        assert [bit(out, i) for i in range(5)] == [x0 and not x1, x0 or x1, not x0, (not x0) or x1, y4], bin(x)


def test_edge_contacts_and_edge_coils_are_true_for_one_scan_per_edge():
    q = scans([
        Rung(P("X0", "M0"), Coil("Y0")),
        Rung(N("X0", "M1"), Coil("Y1")),
        Rung(NO("X1"), PCoil("Y2", "M2")),
        Rung(NO("X1"), NCoil("Y3", "M3")),
    ], SEQ)
    prev = 0
    for x, out in zip(SEQ, q):
        rise, fall = x & ~prev, ~x & prev
        assert [bit(out, i) for i in range(4)] == [bit(rise, 0), bit(fall, 0), bit(rise, 1), bit(fall, 1)], bin(x)
        prev = x


@pytest.mark.parametrize("profile", ["nfo-sinus", "abb-style"])
def test_every_constant_on_a_rung_says_what_it_means(tags, profile):
    """A constant on a rung carries a label (a register, a kind of write, a unit): the drawing puts it
    where a tag's address would be, and without it the technician reads a bare number."""
    from job.session import DriveOptions, build_session
    from plc.ladder import Const
    from plc.ladder.elements import walk

    sess = build_session("demo", plant="standin", drive=DriveOptions(profile=profile), actions=[], tags=tags)
    consts = [(net.number, op) for net in sess.cpu.program.networks for r in getattr(net, "rungs", [])
              for el in walk(r) for op in el.operands() if isinstance(op, Const)]
    assert len(consts) > 100          # the networks' constants were all looked at, not none
    assert [(n, c) for n, c in consts if not (isinstance(c.label, str) and c.label)] == []


@pytest.mark.parametrize("kind", [INIT, MANUAL, FAULT_RESET, PRESET1])
def test_n05_only_a_refused_start_or_speed_drops_the_running_program(tags, kind):
    """A write that fails is only a refused start when it was the start's speed or run command; a failed
    initialisation or preset write leaves a running program (and its motor fan) alone."""
    from networks.n03_05_send_logic import WriteFailed

    b = Bench(tags, WriteFailed())
    b.scan(Bus_Owner=WRITING, MB_ERROR=True, MB_STATUS=ILLEGAL_ADDRESS, Write_Kind=kind, Write_Request=True,
           Program_Active=True, Motor_Fan=True, Req_Run=True)
    assert not b["Write_Request"] and b["Bus_Owner"] == 0            # the write is over either way
    assert b["Program_Active"] and b["Motor_Fan"] and b["Req_Run"] and not b["Start_Refused"]


def test_n15_a_comm_loss_is_raised_once_not_again_on_each_further_error(tags):
    """The alarm, the port's re-initialisation and the loss of bus standby happen when the link is lost;
    the errors that follow while the alarm stands ask for no second re-initialisation."""
    from networks.n15_comm_supervision import CommSupervision

    b = Bench(tags, CommSupervision())
    b.scan(MB_ERROR=True, MB_STATUS=NO_RESPONSE, Drive_Bus_Standby=True)
    assert b["Comm_Fault"] and b["Comm_Reinit"] and not b["Drive_Bus_Standby"]
    b.scan(MB_ERROR=False, Comm_Reinit=False, Drive_Bus_Standby=True)   # network 1 has re-initialised
    for _ in range(3):
        b.scan(MB_ERROR=True, MB_STATUS=NO_RESPONSE)
        assert b["Comm_Fault"] and not b["Comm_Reinit"] and b["Drive_Bus_Standby"]


def test_every_box_of_the_program_gets_a_fresh_instance_of_its_own_kind_for_a_replay(tags):
    """The replay's program status re-runs a network's boxes on fresh instances (plc.ladder.status):
    each must be the same instruction as the live one, and not the live one itself."""
    from job.session import build_session
    from plc.ladder.status import fresh_instances

    sess = build_session("demo", plant="standin", actions=[], tags=tags)
    kinds = set()
    for net in sess.cpu.program.networks:
        if not hasattr(net, "boxes"):
            continue
        fresh = fresh_instances(net)
        assert fresh.keys() == net.instances.keys()
        for name, inst in fresh.items():
            assert type(inst) is type(net.instances[name]) and inst is not net.instances[name], (net.number, name)
            kinds.add(type(inst).__name__)
    assert {"Modbus_Comm_Load", "Modbus_Master", "TP", "R_TRIG"} <= kinds


def test_operands_are_written_as_tia_writes_them():
    """TIA's notation in a LAD drawing: tags in quotes, locals with #, absolute addresses bare, Bool
    constants TRUE and FALSE, an indexed tag with its index in brackets."""
    from plc.ladder import Const, Indexed
    from plc.ladder.elements import operand_text

    assert [operand_text(x) for x in ("Start_Button", "#began", "%I0.1", True, False, 5, 2.5)] == \
        ['"Start_Button"', "#began", "%I0.1", "TRUE", "FALSE", "5", "2.5"]
    assert [str(Const(v, "x")) for v in (True, False, 16.1)] == ["TRUE", "FALSE", "16.1"]
    assert str(Indexed("Step{}_Preset", "#step")) == "Step[#step]_Preset"
    assert str(Indexed("Preset{}_Hz", "Step_Number")) == 'Preset["Step_Number"]_Hz'


def test_n18_n19_counts_wrap_as_dint_across_the_hsc_overflow(tags):
    """The HSC's DInt total wraps from 2**31 - 1 to -2**31; a count since a stored total is a DInt
    difference, so 5 rotations across the wrap are 5, for the program's count and the step's."""
    from networks.n18_rotation_count import RotationCount
    from networks.n19_cyclic_step_count import CyclicStepCount

    b = Bench(tags, RotationCount(), CyclicStepCount())
    b.scan(HSC1_Count=2**31 - 2, Reset_Button=True, Step_Trigger=True)
    b.scan(HSC1_Count=-2**31 + 3, Reset_Button=False)
    assert b["Rotations_Since_Reset"] == 5 and b["Step_Rotations"] == 5


@pytest.mark.parametrize("kind,req", [(INIT, "Req_Init"), (MANUAL, "Req_Manual"), (SPEED, None), (RUN, None),
                                      (FAULT_RESET, "Req_Fault_Reset"),
                                      *((PRESET1 + k, f"Req_Preset{k + 1}") for k in range(7))])
def test_n16_a_write_displaced_by_a_stop_gets_its_own_request_back(tags, kind, req):
    """Kinds as the tag table's Write_Kind describes them: 1 init, 2 manual, 3 speed, 4 run, 5 stop,
    6 fault reset, 11-17 presets 1-7. A stop displaces a loaded write that is not on the wire yet; the
    displaced write is asked for again, as itself, except a start's speed or run, which the stop cancels."""
    from rig.profile import load_profile
    from networks.drive_map import DriveMap
    from networks.n16_write_commands import PRIORITY, WriteCommands

    b = Bench(tags, WriteCommands(DriveMap.from_profile(load_profile("nfo-sinus"))))
    b.scan(Write_Request=True, Write_Kind=kind, Req_Stop=True, Bus_Owner=0)
    assert b["Write_Kind"] == STOP and b["Write_Request"]
    assert [r for r in PRIORITY if b[r]] == ([req] if req else [])


def test_n23_a_step_without_a_preset_wants_no_speed_even_after_one_with(tags):
    """Eqs. 1.26 and 1.27 with the thesis's constants: 32.2 Hz of drive frequency is 2 drum Hz, 24 km/h.
    When the active step's preset goes to none, the wanted speed is 0, not the last one kept."""
    from networks.n23_speed_calc import SpeedCalc

    b = Bench(tags, SpeedCalc())
    b.scan(Step_Number=1, Step1_Preset=2, Preset2_Hz=32.2)
    assert b["Drum_Hz_Wanted"] == pytest.approx(32.2 / 16.1) and b["Speed_Wanted_kmh"] == pytest.approx(24.0)
    b.scan(Step1_Preset=0)
    assert b["Drum_Hz_Wanted"] == 0.0 and b["Speed_Wanted_kmh"] == 0.0


def test_an_unknown_maths_type_is_refused_naming_the_types_there_are():
    from plc.errors import ProgramError
    from plc.ladder import ADD, LadderError

    net = LadderNetwork(1, "n", [Rung(ADD(type_name="Long", IN1=1, IN2=2, OUT="#x"))])
    cpu = CPU(Program([net]), table(), MemoryIO(), VirtualClock(10_000_000))
    with pytest.raises(ProgramError, match=r"maths type 'Long'; expected one of .*\bInt\b.*\bUDInt\b") as err:
        cpu.startup()                   # the rungs are compiled at STARTUP: the CPU does not go to RUN
    assert isinstance(err.value.__cause__, LadderError) and cpu.mode == "STOP"


@pytest.mark.parametrize("raw", [-2701, 13721, 32767])
def test_n26_a_reading_outside_type_k_is_no_temperature_stop(tags, raw):
    """Type K spans -270.0 to 1372.0 °C (raw 0.1 °C); a reading beyond it, or the SM 1231's wire break
    (32767), is not a temperature: network 27's thermocouple fault, never network 26's temperature stop."""
    from networks.n25_read_thermocouples import ReadThermocouples
    from networks.n26_temperature_interlock import TemperatureInterlock

    b = Bench(tags, ReadThermocouples(), TemperatureInterlock())
    b.scan(TC1_Active=True, TC1_Lower=10.0, TC1_Upper=80.0, TC1_Raw=200)
    assert b["TC1_Interval"] and not b["Stop_Temperature"]
    assert not b.scan(TC1_Raw=raw)["Stop_Temperature"]
    assert b.scan(TC1_Raw=13720)["Stop_Temperature"]         # 1372.0 °C is a temperature, above 80
    assert b.scan(TC1_Raw=-2700)["Stop_Temperature"]         # and so is -270.0 °C, below 10


def _nfo():
    from rig.profile import load_profile
    from networks.drive_map import DriveMap

    return DriveMap.from_profile(load_profile("nfo-sinus"))


def test_n16_a_speed_or_preset_the_drive_has_no_register_for_is_skipped(tags):
    """A profile without a speed register (neither a preset select nor a setpoint) or without preset 3's
    register still builds; the request is dropped and the next one goes out in the same scan."""
    from dataclasses import replace

    from networks.n16_write_commands import WriteCommands

    nfo = _nfo()
    presets = tuple(None if k == 2 else p for k, p in enumerate(nfo.presets))
    b = Bench(tags, WriteCommands(replace(nfo, preset_select=None, setpoint_hz=None, presets=presets)))
    b.scan(Req_Speed=True, Req_Run=True)
    assert b["Write_Request"] and b["Write_Kind"] == RUN and not b["Req_Speed"]
    b.scan(Write_Request=False, Req_Preset3=True, Req_Preset4=True)
    assert b["Write_Request"] and b["Write_Kind"] == PRESET1 + 3 and not b["Req_Preset3"]


def test_n16_an_active_program_with_no_step_does_not_advance(tags):
    """Step 0 is no step: the cyclic program looks at a step's rotations only once a step is active."""
    from networks.n16_write_commands import WriteCommands

    b = Bench(tags, WriteCommands(_nfo()))
    b.scan(Program_Active=True, Step_Number=0, Steps_In_Program=2, Cycles_In_Program=1, Step_Rotations=5)
    assert b["Step_Number"] == 0 and not b["Step_Trigger"] and not b["Req_Speed"]


@pytest.mark.parametrize("raw", [13721, 32767])
def test_n28_a_reading_beyond_type_k_is_no_reason_to_cool(tags, raw):
    """Only a type K temperature (at most 1372.0 °C, raw 13720) is a valid reading for the cooling;
    one just beyond it is not, however hot it would read."""
    from networks.n25_read_thermocouples import ReadThermocouples
    from networks.n28_cooling_control import CoolingControl

    b = Bench(tags, ReadThermocouples(), CoolingControl())
    others = {f"TC{n}_Raw": 32767 for n in (2, 3, 4)}
    assert b.scan(Cooling_Limit=40.0, Cooling_On=True, TC1_Raw=13720, **others)["Cooling_Demand"]
    assert not b.scan(TC1_Raw=raw)["Cooling_Demand"]


def test_n16_a_constant_two_word_write_fills_both_data_words():
    """A constant written to a 32-bit register (here the SINT32 current register, in mA) goes out as its
    high word then its low word: -2.5 A is -2500 mA, 16#FFFF then 16#F63C."""
    from rig.profile import Role
    from networks.drive_map import Param
    from networks.n16_write_commands import load

    wide = Param(_nfo().profile.field(Role.current_a), 40001)
    boxes = {b.outs.get("OUT1"): b.pins.get("IN") for b in load(INIT, wide, -2.5) if getattr(b, "outs", None)}
    assert (boxes["Write_Len"].value, boxes["Write_Data0"].value, boxes["Write_Data1"].value) == (2, 0xFFFF, 0xF63C)


def test_n16_each_encoding_box_is_named_after_its_kind_of_write():
    """The value boxes are drawn and traced by name: Encode_3 for the speed, Encode_11.. for the presets."""
    from networks.n16_write_commands import WriteCommands
    from plc.ladder import Calc
    from plc.ladder.elements import walk

    net = WriteCommands(_nfo())
    names = {el.name for r in net.rungs for el in walk(r) if isinstance(el, Calc)}
    assert names == {"Encode_3", *(f"Encode_{10 + k}" for k in range(1, 8))}


def test_not_in_a_parallel_branch_inverts_the_power_that_branch_gets():
    """LAD's NOT inverts the RLO where it stands: in a branch that is the power at the branch point
    through the branch's own contacts, so -| X2 |-+-| X0 |-|NOT|-+- is NOT (X2 AND X0) OR (X2 AND X1)."""
    from itertools import product

    seq = [x0 | x1 << 1 | x2 << 2 for x2, x1, x0 in product((0, 1), repeat=3)]
    q = scans([Rung(NO("X2"), Parallel((NO("X0"), NOT()), NO("X1")), Coil("Y0"))], seq)
    for x, out in zip(seq, q):
        x0, x1, x2 = bit(x, 0), bit(x, 1), bit(x, 2)
        assert bit(out, 0) == ((not (x2 and x0)) or (x2 and x1)), bin(x)


def test_boxes_with_and_without_an_output_compile_and_compute_as_iec_defines_them():
    """LIMIT clamps IN to [MN, MX]; NORM_X is (VALUE - MIN) / (MAX - MIN); SCALE_X is VALUE * (MAX - MIN) + MIN.
    A box whose output is wired nowhere still runs (its ENO goes on)."""
    from plc.ladder import DIV, LIMIT, NORM_X, SCALE_X

    t = [Tag(name="X0", address="%I0.0", type="Bool"), *(Tag(name=f"Y{i}", address=f"%Q0.{i}", type="Bool") for i in range(4)),
         Tag(name="V0", address="%MW20", type="Int"), Tag(name="F0", address="%MD24", type="Real"),
         Tag(name="F1", address="%MD28", type="Real")]
    net = LadderNetwork(1, "boxes", [
        Rung(NO("X0"), LIMIT(MN=0, IN=9, MX=5, OUT="V0"), NORM_X(MIN=10.0, VALUE=15.0, MAX=30.0, OUT="F0"),
             SCALE_X(MIN=4.0, VALUE=0.25, MAX=20.0, OUT="F1")),
        Rung(NO("X0"), LIMIT(MN=0, IN=9, MX=5), Coil("Y0")),
        Rung(NO("X0"), NORM_X(MIN=0.0, VALUE=1.0, MAX=2.0), SCALE_X(MIN=0.0, VALUE=1.0, MAX=2.0), Coil("Y1")),
        Rung(NO("X0"), DIV(IN1=1.0, IN2=4.0), Coil("Y2")),
    ])
    io = MemoryIO()
    cpu = CPU(Program([net]), TagTable(t, file="<boxes>"), io, VirtualClock(10_000_000))
    cpu.startup()
    io.inputs[0] = 1
    cpu.scan()
    assert cpu.read("V0") == 5 and cpu.read("F0") == pytest.approx(0.25) and cpu.read("F1") == pytest.approx(8.0)
    assert cpu.read("Y0") and cpu.read("Y1") and cpu.read("Y2")


def test_a_coil_on_an_indexed_tag_writes_the_tag_the_index_points_at():
    from plc.ladder import MOVE, Indexed

    q = scans([Rung(MOVE(IN=2, OUT1="#i")), Rung(NO("X0"), Coil(Indexed("Y{}", "#i")))], [1, 0, 1])
    assert q == [0b100, 0, 0b100]


def test_a_box_input_left_unwired_takes_its_default():
    """IEC defaults: PT = T#0s (a TON with no preset follows IN at once), R = FALSE, PV = 0."""
    from plc.ladder import CTU, TON

    q = scans([Rung(NO("X0"), TON("T"), Coil("Y0")), Rung(NO("X1"), CTU("C"), Coil("Y1"))], [0, 1, 2, 0])
    assert [bit(v, 0) for v in q] == [False, True, False, False]
    assert all(bit(v, 1) for v in q)                                 # Q is CV >= PV: 0 >= 0 at once


def test_constants_that_are_no_python_literal_keep_their_own_values():
    """-inf, +inf and NaN are bound into the compiled code by value; each stays itself."""
    import math

    from plc.ladder import MOVE

    t = [Tag(name=f"F{i}", address=f"%MD{20 + 4 * i}", type="Real") for i in range(3)]
    net = LadderNetwork(1, "k", [Rung(MOVE(IN=float("-inf"), OUT1="F0"), MOVE(IN=float("inf"), OUT1="F1"),
                                      MOVE(IN=float("nan"), OUT1="F2"))])
    cpu = CPU(Program([net]), TagTable(t, file="<k>"), MemoryIO(), VirtualClock(10_000_000))
    cpu.startup()
    cpu.scan()
    assert cpu.read("F0") == float("-inf") and cpu.read("F1") == float("inf") and math.isnan(cpu.read("F2"))


def test_a_nested_series_and_an_indexed_contact_with_an_offset():
    """A tuple inside a rung is a series of its own (X0 AND X1 AND NOT X2); `Indexed(..., offset=1)`
    reads the tag one past the index, as "X"[#i + 1] does."""
    from plc.ladder import MOVE, Indexed

    seq = list(range(8))
    q = scans([Rung(NO("X0"), (NO("X1"), NC("X2")), Coil("Y0")),
               Rung(MOVE(IN=1, OUT1="#i")), Rung(NO(Indexed("X{}", "#i", 1)), Coil("Y1"))], seq)
    for x, out in zip(seq, q):
        assert bit(out, 0) == (bit(x, 0) and bit(x, 1) and not bit(x, 2)) and bit(out, 1) == bit(x, 2), bin(x)


def test_div_by_zero_leaves_out_alone_and_its_eno_off_compiled_and_in_the_status_view():
    """S7-1200 DIV: for IN2 = 0 the result is not written and ENO is FALSE, so what follows gets no power."""
    from plc.ladder import DIV
    from plc.ladder.status import Overlay, evaluate

    t = [Tag(name="X0", address="%I0.0", type="Bool"), Tag(name="Y0", address="%Q0.0", type="Bool"),
         Tag(name="F0", address="%MD20", type="Real"), Tag(name="F1", address="%MD24", type="Real")]
    net = LadderNetwork(1, "div", [Rung(NO("X0"), DIV(IN1=6.0, IN2="F1", OUT="F0"), Coil("Y0"))])
    io = MemoryIO()
    cpu = CPU(Program([net]), TagTable(t, file="<div>"), io, VirtualClock(10_000_000))
    cpu.startup()
    io.inputs[0] = 1
    for divisor, out, powered in ((2.0, 3.0, True), (0.0, 3.0, False), (4.0, 1.5, True)):
        cpu.modify("F1", divisor)
        cpu.scan()
        assert (cpu.read("F0"), cpu.read("Y0")) == (out, powered), divisor
        status = evaluate(net, Overlay(cpu.read, cpu.now_ns))
        cut = [eid for eid, (p_in, p_out) in status.flow.items() if p_in and not p_out]   # the DIV, when IN2 = 0
        assert len(cut) == (0 if powered else 1), (divisor, status.flow)


def test_an_indexed_coil_with_an_offset_writes_the_tag_the_index_plus_offset_points_at():
    from plc.ladder import MOVE, Indexed

    q = scans([Rung(MOVE(IN=2, OUT1="#i")), Rung(NO("X0"), Coil(Indexed("Y{}", "#i", 3)))], [1, 0, 1])
    assert q == [0b100000, 0, 0b100000]


def test_the_status_walk_writes_an_indexed_coil_with_its_offset_as_the_cpu_does():
    """The replay's interpreter (status walk with execute) and the compiled code agree on Indexed(…, offset)."""
    from plc.ladder import MOVE, Indexed
    from plc.ladder.status import evaluate, fresh_instances

    rungs = [Rung(MOVE(IN=2, OUT1="#i")), Rung(NO("X0"), Coil(Indexed("Y{}", "#i", 3)))]
    net = LadderNetwork(1, "oracle", rungs)
    io = MemoryIO()
    cpu = CPU(Program([net]), table(), io, VirtualClock(10_000_000))
    cpu.startup()
    instances, statics = fresh_instances(net), list(net.statics)
    net.run = lambda s: evaluate(net, s, instances, statics, execute=True, strict=True)
    io.inputs[0] = 1
    cpu.scan()
    assert cpu.memory.areas["Q"][0] == 0b100000          # Y5 = Y[2 + 3]
