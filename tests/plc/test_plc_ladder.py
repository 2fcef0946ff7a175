"""The ladder declaration (plc.ladder): compiled code against the interpreter, tracing, errors, the drawing.

The property test builds random rungs from every kind of element and runs them
three ways on the same inputs: compiled and bound to memory (untraced), compiled
through the tracing context, and interpreted element by element
(`plc.ladder.status.evaluate(execute=True)`). The memory must agree after every scan.
"""
from __future__ import annotations

import html
import re

import pytest
from hypothesis import given, settings, strategies as st

from plc.clock import VirtualClock
from plc.cpu import CPU
from plc.io import MemoryIO
from plc.errors import ProgramError
from plc.ladder import (
    ADD, CMP, CTD, CTU, CTUD, DIV, F_TRIG, IN_RANGE, LIMIT, MAX, MIN, MOVE, MUL, N, NC, NCoil, NO, NORM_X, NOT,
    OUT_RANGE, P, PCoil, R, R_TRIG, S, SCALE_X, SUB, TOF, TON, TONR, TP, Coil, Const, Indexed, LadderError,
    LadderNetwork, Parallel, Rung,
)
from plc.ladder.status import Overlay, evaluate, fresh_instances
from plc.ladder.svg import OFF, ON, render_network
from plc.program import Program
from plc.tags import Tag, TagTable
from plc.trace import TraceWriter

BITS = [f"X{i}" for i in range(6)]
WORDS = ["W0", "W1"]


def table() -> TagTable:
    t = [Tag(name=f"X{i}", address=f"%I0.{i}", type="Bool", description=f"input {i}") for i in range(6)]
    t += [Tag(name=f"Y{i}", address=f"%Q0.{i}", type="Bool") for i in range(6)]
    t += [Tag(name="W0", address="%IW2", type="Int"), Tag(name="W1", address="%IW4", type="Int")]
    t += [Tag(name=f"V{i}", address=f"%MW{10 + 2 * i}", type="Int") for i in range(3)]
    t += [Tag(name="F0", address="%MD20", type="Real"), Tag(name="D0", address="%MD24", type="DInt")]
    t += [Tag(name=f"M{i}", address=f"%M30.{i}", type="Bool") for i in range(4)]
    return TagTable(t, file="<ladder test>")


# -- random rungs ------------------------------------------------------------------------------

contact = st.one_of(
    st.builds(NO, st.sampled_from(BITS + ["Y0", "Y1", "#a"])),
    st.builds(NC, st.sampled_from(BITS + ["Y2", "#b"])),
    st.builds(lambda t, m: P(t, m), st.sampled_from(BITS), st.sampled_from(["M0", "#pm"])),
    st.builds(lambda t: N(t, "#nm"), st.sampled_from(BITS)),
    st.builds(lambda a, op, b: CMP(a, op, b), st.sampled_from(WORDS + ["V0"]), st.sampled_from(["==", "<>", ">", ">=", "<", "<="]),
              st.one_of(st.sampled_from(WORDS), st.integers(-5, 5))),
    st.builds(lambda v: IN_RANGE(-3, v, 3), st.sampled_from(WORDS)),
    st.builds(lambda v: OUT_RANGE(-2, v, 2), st.sampled_from(WORDS)),
    st.just(NOT()),
)
coil = st.one_of(
    st.builds(Coil, st.sampled_from(["Y0", "Y1", "Y2", "#a", "#b"])),
    st.builds(S, st.sampled_from(["Y3", "#b"])),
    st.builds(R, st.sampled_from(["Y3", "Y4"])),
    st.builds(lambda o: PCoil(o, "M1"), st.sampled_from(["Y5"])),
    st.builds(lambda o: NCoil(o, "M2"), st.sampled_from(["Y4"])),
)
_names = iter(range(10**9))


def _box(kind: str):
    n = f"B{next(_names)}"
    return {
        "TON": lambda: TON(n, PT=st_pt(), ET="D0"),
        "TOF": lambda: TOF(n, PT=30),
        "TP": lambda: TP(n, PT=40),
        "TONR": lambda: TONR(n, R="X5", PT=50),
        "R_TRIG": lambda: R_TRIG(n),
        "F_TRIG": lambda: F_TRIG(n),
        "CTU": lambda: CTU(n, R="X4", PV=3, CV="V1"),
        "CTD": lambda: CTD(n, LD="X4", PV=2, CV="V2"),
        "CTUD": lambda: CTUD(n, "DInt", CD="X3", R="X5", PV=2, CV="D0"),
        "MOVE": lambda: MOVE(IN="W0", OUT1="V0"),
        "ADD": lambda: ADD(type_name="Int", IN1="V0", IN2=30000, OUT="V0"),
        "SUB": lambda: SUB(IN1="W0", IN2="W1", OUT="#diff"),
        "MUL": lambda: MUL(IN1="W1", IN2=3, OUT="V2"),
        "DIV": lambda: DIV(IN1="W0", IN2="W1", OUT="F0"),
        "MIN": lambda: MIN(IN1="W0", IN2="W1", OUT="V1"),
        "MAX": lambda: MAX(IN1="W0", IN2=Const(0, "zero"), OUT="V1"),
        "LIMIT": lambda: LIMIT(MN=-1, IN="W0", MX=2, OUT="V2"),
        "NORM_X": lambda: NORM_X(MIN=-10, VALUE="W0", MAX=10, OUT="#norm"),
        "SCALE_X": lambda: SCALE_X(MIN=0.0, VALUE="#norm", MAX=50.0, OUT="F0"),
        "INDEXED": lambda: MOVE(IN=Indexed("V{}", "#i", 0), OUT1="V2"),
    }[kind]()


def st_pt():
    return 20


boxes = st.sampled_from(["TON", "TOF", "TP", "TONR", "R_TRIG", "F_TRIG", "CTU", "CTD", "CTUD", "MOVE", "ADD",
                         "SUB", "MUL", "DIV", "MIN", "MAX", "LIMIT", "NORM_X", "SCALE_X", "INDEXED"]).map(_box)
element = st.deferred(lambda: st.one_of(contact, contact, boxes, coil,
                                        st.lists(st.lists(element, min_size=1, max_size=3), min_size=2, max_size=3)
                                        .map(lambda bs: Parallel(*bs))))
rung = st.lists(element, min_size=1, max_size=6).map(lambda items: Rung(*items))
program = st.lists(rung, min_size=1, max_size=4)
inputs = st.lists(st.tuples(st.integers(0, 63), st.integers(-6, 6), st.integers(-6, 6), st.integers(5, 25)),
                  min_size=5, max_size=40)


def _make(rungs):
    # A fresh copy of the declaration each time: a network owns its boxes' instances.
    import copy

    return LadderNetwork(1, "random", copy.deepcopy(rungs))


def _run(rungs, seq, mode):
    tags = table()
    net = _make(rungs)
    io = MemoryIO()
    trace = TraceWriter(None) if mode == "traced" else None
    cpu = CPU(Program([net]), tags, io, VirtualClock(10_000_000), trace=trace)
    if mode == "interpreted":
        instances, statics = fresh_instances(net), [False] * len(net.statics)
        net.run = lambda s: evaluate(net, s, instances, statics, execute=True, strict=True)
    cpu.startup()
    states = []
    for bits, w0, w1, dt in seq:
        io.inputs[0] = bits
        io.inputs[2:4] = w0.to_bytes(2, "big", signed=True)
        io.inputs[4:6] = w1.to_bytes(2, "big", signed=True)
        cpu.clock.cycle_ns = dt * 1_000_000
        try:
            cpu.scan()
        except Exception as exc:                      # e.g. NORM_X with MIN = MAX: the same failure every way
            states.append(("stop", type(exc).__name__))
            break
        states.append((bytes(cpu.memory.areas["Q"][:2]), bytes(cpu.memory.areas["M"][10:40])))
    return states


@settings(max_examples=120, deadline=None)
@given(rungs=program, seq=inputs)
def test_compiled_traced_and_interpreted_rungs_agree(rungs, seq):
    direct = _run(rungs, seq, "direct")
    assert _run(rungs, seq, "traced") == direct
    assert _run(rungs, seq, "interpreted") == direct


def test_the_compiler_binds_memory_when_untraced_and_goes_through_the_context_when_traced():
    net = LadderNetwork(1, "n", [Rung(NO("X0"), NC("X1"), Coil("Y0"))])
    cpu = CPU(Program([net]), table(), MemoryIO(), VirtualClock(10_000_000))
    assert "s['X0']" in net.source()
    direct = net.source(cpu.ctx)
    assert "s['X0']" not in direct and "b0[0] & 1 != 0" in direct


def test_a_traced_rung_records_only_the_contacts_that_decided_it():
    """Series contacts after an open one are not read: the trace names what decided the rung."""
    net = LadderNetwork(1, "n", [Rung(NO("X0"), NO("X1"), Parallel(NO("X2"), NO("X3")), Coil("Y0"))])
    io, writer = MemoryIO(), TraceWriter(None)
    cpu = CPU(Program([net]), table(), io, VirtualClock(10_000_000), trace=writer)
    cpu.startup()
    cpu.scan()
    assert writer.records[-1]["networks"][0]["r"] == {"X0": False}
    io.inputs[0] = 0b0111
    cpu.scan()
    assert writer.records[-1]["networks"][0]["r"] == {"X0": True, "X1": True, "X2": True}
    assert writer.records[-1]["networks"][0]["w"] == {"Y0": True}


def test_boxes_with_an_input_of_their_own_run_every_scan_and_enabled_boxes_only_while_enabled():
    net = LadderNetwork(1, "n", [Rung(NO("X0"), TON("T", PT=30), Coil("Y0")),
                                 Rung(NO("X1"), MOVE(IN="W0", OUT1="V0"))])
    io = MemoryIO()
    cpu = CPU(Program([net]), table(), io, VirtualClock(10_000_000))
    cpu.startup()
    io.inputs[0], io.inputs[3] = 1, 7
    for _ in range(3):
        cpu.scan()
    assert not cpu.read("Y0") and cpu.read("V0") == 0          # 20 ms of 30: not yet; MOVE not enabled
    cpu.scan()
    io.inputs[0] = 2
    cpu.scan()
    assert not cpu.read("Y0") and net.instances["T"].ET == 0 and cpu.read("V0") == 7


@pytest.mark.parametrize("build,message", [
    (lambda: LadderNetwork(3, "n", [Rung(NO("Nope"), Coil("Y0"))]), "network 3, rung 1"),
    (lambda: LadderNetwork(3, "n", [Rung(Coil(5))]), "cannot write to 5"),
    (lambda: LadderNetwork(3, "n", [Rung(NO("#T.Q"), Coil("Y0"))]), "no box named 'T'"),
    (lambda: LadderNetwork(3, "n", [Rung(TON("T", PT=1), TON("T", PT=1))]), "two boxes named 'T'"),
    (lambda: TON("T", PTT=5), "no pin 'PTT'"),
    (lambda: TON(PT=5), "needs a name"),
    (lambda: CMP("W0", "=<", 1), "CMP: operator"),
    (lambda: MOVE(IN=1, OUT1=2), "must go to a tag or a local"),
    (lambda: TON("T", "DInt", PT=5), "only counters and the maths take a type"),
    (lambda: LadderNetwork(3, "n", [NO("X0")]), "is not a Rung"),
])
def test_a_declaration_that_cannot_run_says_where(build, message):
    """Refused when it is declared, or when STARTUP compiles it (the CPU then stays in STOP)."""
    with pytest.raises((LadderError, ProgramError), match=re.escape(message)):
        net = build()
        cpu = CPU(Program([net]), table(), MemoryIO(), VirtualClock(10_000_000))
        cpu.startup()
        net.run(cpu.ctx)


def test_integer_maths_wraps_round_its_type_as_the_cpu_does():
    net = LadderNetwork(1, "n", [Rung(ADD(type_name="Int", IN1=32767, IN2=1, OUT="V0")),
                                 Rung(SUB(type_name="DInt", IN1=-2**31, IN2=1, OUT="D0"))])
    cpu = CPU(Program([net]), table(), MemoryIO(), VirtualClock(10_000_000))
    cpu.run(cycles=1)
    assert cpu.read("V0") == -32768 and cpu.read("D0") == 2**31 - 1


def _status_net():
    return LadderNetwork(7, "Lamp", [
        Rung(Parallel(NO("X0"), NO("Y0")), NC("X1"), Coil("Y0"), TON("Delay", PT=30, ET="D0"), Coil("Y1"),
             comment="seal-in, then the lamp after 30 ms"),
        Rung(CMP("W0", ">", 2), MOVE(IN="W0", OUT1="V0")),
    ], comment="Network 7: a lamp.\n\nThe motor seals itself in; the lamp follows after a delay.")


def test_the_drawing_names_every_operand_with_its_address_and_comment():
    svg = html.unescape(render_network(_status_net(), table()))
    for text in ('"X0"', "%I0.0", "input 0", '"Y1"', "%Q0.1", "#Delay", "TON", "Network 7: Lamp",
                 "seal-in, then the lamp after 30 ms", "The motor seals itself in"):
        assert text in svg, text
    assert "style=" not in svg          # the HMI's content security policy allows no inline style


def test_program_status_is_solid_green_where_power_flows_and_dashed_blue_where_not():
    net = _status_net()
    io = MemoryIO()
    cpu = CPU(Program([net]), table(), io, VirtualClock(10_000_000))
    cpu.startup()
    io.inputs[0], io.inputs[3] = 1, 1          # X0 on, W0 = 1 (the compare does not hold)
    cpu.scan()
    status = evaluate(net, Overlay(cpu.read, cpu.now_ns))
    seal, ton = net.rungs[0].items[0], net.rungs[0].items[3]
    assert status.flow[seal.id] == (True, True) and status.flow[ton.id] == (True, False)
    assert status.values[ton.id]["ET"] == 0 and status.values[ton.id]["PT"] == 30
    svg = render_network(net, table(), status, forced={"%I0.1"})
    assert f'stroke="{ON}"' in svg and f'stroke="{OFF}"' in svg and 'stroke-dasharray="5 3"' in svg
    assert ">F</text>" in svg                  # X1 is forced: TIA's red F
    assert status == evaluate(net, Overlay(cpu.read, cpu.now_ns))  # looking changes nothing


def test_tp_a_rising_edge_in_the_scan_the_pulse_ends_starts_a_new_pulse():
    """The S7-1200 behaviour (S7-1200 System Manual A5E02486680, "Timers": the table of the effect of
    changes of PT and IN, and the note on timer updates): a timer update takes the elapsed time
    since START and compares it with PT, and a change of IN has no effect only *while the timer runs*.
    In the update where ET reaches PT the pulse is over, so an edge of IN there starts the next one
    (awlsim's SFB 3 ignores it: docs/runtime.md)."""
    net = LadderNetwork(1, "pulse", [Rung(NO("X0"), TP("P", PT=50), Coil("Y0"))])
    io = MemoryIO()
    cpu = CPU(Program([net]), table(), io, VirtualClock(10_000_000))
    cpu.startup()
    q = []
    for x0 in (1, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1):   # 50 ms after the first edge, IN rises again
        io.inputs[0] = x0
        cpu.scan()
        q.append(cpu.read("Y0"))
    assert q == [True] * 5 + [True] * 5 + [False]
    assert net.instances["P"].ET == 50
