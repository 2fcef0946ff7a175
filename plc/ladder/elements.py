"""The ladder declaration: operands, contacts, coils, boxes, and how they are joined.

A rung is a `Series` of elements read left to right; `Parallel` puts branches
under each other (an OR of their power flows). Every element takes the power
flow coming in from its left (the RLO) and hands one on to its right:

- contacts pass it on when their operand closes them (`NO`, `NC`, the edge
  contacts `P` and `N` with their edge memory bit, the compare contacts `CMP`,
  `IN_RANGE`, `OUT_RANGE`) and `NOT` inverts it;
- coils write it (`Coil`), or set / reset on it (`S`, `R`), or write its edges
  (`PCoil`, `NCoil`), and pass it on unchanged;
- boxes take it as their enable or first input (EN, IN, CLK, CU, CD) and hand on
  ENO or Q.

Operands are written as in TIA: ``"Start_Button"`` is a tag of the tag table (or a
``%`` address), ``"#began"`` a local of the network (a static: it keeps its value
from scan to scan, as the statics of an FB's instance DB), ``"#Pulse.Q"`` an output
of the box instance named ``Pulse``, ``"#Initial_Call"`` OB1's start information;
numbers and `Const` are constants; `Indexed` picks a tag by an index operand, as
``"Steps".Step[#n]`` does in TIA.

Boxes use the instruction classes of `plc.instructions` and `plc.modbus`, so a
declared TON is the same TON a Python network calls.
"""
from __future__ import annotations

from dataclasses import dataclass, fields, is_dataclass
from typing import Any, Callable

from plc.errors import PLCError


class LadderError(PLCError):
    """A ladder declaration that cannot run: names the network, the rung and the element."""


# -- operands ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Const:
    """A constant; `label` is what the drawing shows beside the value (e.g. the register's name)."""

    value: Any
    label: str = ""

    def __str__(self) -> str:
        return _literal(self.value)


@dataclass(frozen=True)
class Indexed:
    """The tag `template.format(index)`: ``Indexed("Step{}_Rotations", "Step_Number")``.

    `offset` is added to the index first (``max(Step_Number, 1)`` is a `Calc` of its own).
    """

    template: str
    index: "Operand"
    offset: int = 0

    def __str__(self) -> str:
        return self.template.replace("{}", f"[{operand_text(self.index)}]")


Operand = str | int | float | bool | Const | Indexed
SYSTEM = {"#Initial_Call": "initial_call", "#First_Scan": "first_scan"}
"""OB1's start information: read from the scan context, never from a tag."""


def operand_kind(op: Operand) -> str:
    """'tag', 'local', 'member', 'system', 'const' or 'indexed'."""
    if isinstance(op, str):
        if op in SYSTEM:
            return "system"
        if op.startswith("#"):
            return "member" if "." in op else "local"
        return "tag"
    if isinstance(op, Indexed):
        return "indexed"
    return "const"


def operand_text(op: Operand) -> str:
    if isinstance(op, str):
        return op if op.startswith(("#", "%")) else f'"{op}"'
    if isinstance(op, (Const, Indexed)):
        return str(op)
    return _literal(op)


def _literal(v: Any) -> str:
    if v is True or v is False:
        return "TRUE" if v else "FALSE"
    return repr(v)


# -- elements -----------------------------------------------------------------------------


class Element:
    """Something on a rung: takes the power flow from its left, hands one on to its right."""

    kind = "element"

    def operands(self) -> list[Operand]:
        """What the element reads or writes: a contact's or coil's fields, in order."""
        return [getattr(self, f.name) for f in fields(self)] if is_dataclass(self) else []


@dataclass(eq=False)
class NO(Element):
    """Normally open contact -| |-: passes the power flow when the operand is TRUE."""

    op: Operand
    kind = "contact"


@dataclass(eq=False)
class NC(Element):
    """Normally closed contact -|/|-: passes the power flow when the operand is FALSE."""

    op: Operand
    kind = "contact"


@dataclass(eq=False)
class P(Element):
    """Positive edge contact -|P|-: TRUE in the scan the operand rises; `M` keeps its last state."""

    op: Operand
    M: str
    kind = "contact"


@dataclass(eq=False)
class N(Element):
    """Negative edge contact -|N|-: TRUE in the scan the operand falls; `M` keeps its last state."""

    op: Operand
    M: str
    kind = "contact"


@dataclass(eq=False)
class NOT(Element):
    """-|NOT|-: inverts the power flow."""

    kind = "contact"


COMPARE = {"==": "==", "<>": "!=", ">": ">", ">=": ">=", "<": "<", "<=": "<="}


@dataclass(eq=False)
class CMP(Element):
    """Compare contact (CMP ==, <>, >, >=, <, <=): passes the power flow when IN1 op IN2 holds."""

    IN1: Operand
    op: str
    IN2: Operand
    kind = "compare"

    def __post_init__(self):
        if self.op not in COMPARE:
            raise LadderError(f"CMP: operator {self.op!r}; expected one of {' '.join(COMPARE)}")

    def operands(self):
        return [self.IN1, self.IN2]


@dataclass(eq=False)
class IN_RANGE(Element):
    """IN_RANGE contact: passes the power flow when MIN <= VAL <= MAX."""

    MIN: Operand
    VAL: Operand
    MAX: Operand
    kind = "compare"


@dataclass(eq=False)
class OUT_RANGE(Element):
    """OUT_RANGE contact: passes the power flow when VAL < MIN or VAL > MAX."""

    MIN: Operand
    VAL: Operand
    MAX: Operand
    kind = "compare"


@dataclass(eq=False)
class Coil(Element):
    """Assignment -( )-: the operand takes the power flow's state, which passes on unchanged."""

    op: str
    kind = "coil"


@dataclass(eq=False)
class S(Element):
    """Set coil -(S)-: the operand becomes TRUE while power flows; else it is left alone."""

    op: str
    kind = "coil"


@dataclass(eq=False)
class R(Element):
    """Reset coil -(R)-: the operand becomes FALSE while power flows; else it is left alone."""

    op: str
    kind = "coil"


@dataclass(eq=False)
class PCoil(Element):
    """-(P)-: the operand is TRUE for the scan in which the power flow rises; `M` keeps its last state."""

    op: str
    M: str
    kind = "coil"


@dataclass(eq=False)
class NCoil(Element):
    """-(N)-: the operand is TRUE for the scan in which the power flow falls; `M` keeps its last state."""

    op: str
    M: str
    kind = "coil"



# -- boxes ----------------------------------------------------------------------------------


class Box(Element):
    """A box: `pins` are its inputs (operands), `outs` its outputs wired to operands.

    Subclasses say which instruction runs (`call`), which input the power flow feeds
    (`flow_pin`), what it hands on (`flow_out`: ENO or an output), and whether it runs
    only while enabled (`enabled_only`: MOVE and the maths) or every scan (timers,
    counters, edges, whose input is the power flow).
    """

    kind = "box"
    instruction = ""
    flow_pin = "EN"
    flow_out = "ENO"
    enabled_only = True
    stateful = False
    inputs: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()

    def __init__(self, name: str = "", pins: dict[str, Operand] | None = None,
                 outs: dict[str, str] | None = None) -> None:
        self.name, self.pins, self.outs = name, dict(pins or {}), dict(outs or {})

    def operands(self):
        return [*self.pins.values(), *self.outs.values()]

    def make(self) -> Any:
        """The instance (its instance DB) of a stateful box, made when the network is built."""
        raise NotImplementedError

    def fresh(self) -> Any:
        """Another instance, for re-running the box away from the live one (the replay's status)."""
        return self.make()

    @property
    def title(self) -> str:
        return self.instruction


def _box(cls_name: str, instruction: str, inputs: tuple[str, ...], outputs: tuple[str, ...], flow_pin: str,
         flow_out: str, factory: Callable[["Box"], Any] | None, enabled_only: bool, doc: str,
         typed: bool = False) -> type:
    """Declare one box type: `TON("Delay", PT=500, ET="Delay_ms")`, `CTU("Parts", "DInt", PV=10)`."""

    def __init__(self, name: str = "", type_name: str | None = None, **wiring: Operand) -> None:
        if type_name is not None and not typed:
            raise LadderError(f"{instruction} {name}: only counters and the maths take a type")
        Box.__init__(self, name=name)
        self.type_name = type_name
        for pin, op in wiring.items():
            if pin in inputs:
                self.pins[pin] = op
            elif pin in outputs:
                if not isinstance(op, str):
                    raise LadderError(f"{instruction} {name}: output {pin} must go to a tag or a local, not {op!r}")
                self.outs[pin] = op
            else:
                raise LadderError(f"{instruction} {name}: no pin {pin!r}; inputs {', '.join(inputs) or '-'}, "
                                  f"outputs {', '.join(outputs) or '-'}")
        if factory is not None and not name:
            raise LadderError(f"{instruction}: a box with an instance needs a name")

    attrs = {"__init__": __init__, "__doc__": doc, "instruction": instruction, "inputs": inputs,
             "outputs": outputs, "flow_pin": flow_pin, "flow_out": flow_out, "enabled_only": enabled_only,
             "stateful": factory is not None}
    if factory is not None:
        attrs["make"] = factory
    return type(cls_name, (Box,), attrs)


def _new(name: str, typed: bool = False):
    """A factory of the `plc.instructions` class `name` (a counter gets its box's integer type)."""
    def make(box: Box):
        from plc import instructions
        cls = getattr(instructions, name)
        return cls(box.type_name or "Int") if typed else cls()
    return make


TON = _box("TON", "TON", ("PT",), ("Q", "ET"), "IN", "Q", _new("TON"), False,
           "On-delay timer box: IN is the power flow, Q goes on to the right.")
TOF = _box("TOF", "TOF", ("PT",), ("Q", "ET"), "IN", "Q", _new("TOF"), False,
           "Off-delay timer box: IN is the power flow, Q goes on to the right.")
TP = _box("TP", "TP", ("PT",), ("Q", "ET"), "IN", "Q", _new("TP"), False,
          "Pulse timer box: IN is the power flow, Q goes on to the right.")
TONR = _box("TONR", "TONR", ("R", "PT"), ("Q", "ET"), "IN", "Q", _new("TONR"), False,
            "Time accumulator box: IN is the power flow, R resets, Q goes on to the right.")
R_TRIG = _box("R_TRIG", "R_TRIG", (), ("Q",), "CLK", "Q", _new("R_TRIG"), False,
              "Rising-edge box: CLK is the power flow, Q is TRUE for the scan it rises.")
F_TRIG = _box("F_TRIG", "F_TRIG", (), ("Q",), "CLK", "Q", _new("F_TRIG"), False,
              "Falling-edge box: CLK is the power flow, Q is TRUE for the scan it falls.")
CTU = _box("CTU", "CTU", ("R", "PV"), ("Q", "CV"), "CU", "Q", _new("CTU", True), False,
           "Up-counter box: CU is the power flow, Q goes on.", typed=True)
CTD = _box("CTD", "CTD", ("LD", "PV"), ("Q", "CV"), "CD", "Q", _new("CTD", True), False,
           "Down-counter box: CD is the power flow, Q goes on.", typed=True)
CTUD = _box("CTUD", "CTUD", ("CD", "R", "LD", "PV"), ("QU", "QD", "CV"), "CU", "QU", _new("CTUD", True), False,
            "Up-down counter box: CU is the power flow, QU goes on.", typed=True)

MOVE = _box("MOVE", "MOVE", ("IN",), ("OUT1",), "EN", "ENO", None, True, "MOVE: OUT1 := IN while enabled.")
ADD = _box("ADD", "ADD", ("IN1", "IN2"), ("OUT",), "EN", "ENO", None, True, typed=True, doc="ADD: OUT := IN1 + IN2.")
SUB = _box("SUB", "SUB", ("IN1", "IN2"), ("OUT",), "EN", "ENO", None, True, typed=True, doc="SUB: OUT := IN1 - IN2.")
MUL = _box("MUL", "MUL", ("IN1", "IN2"), ("OUT",), "EN", "ENO", None, True, typed=True, doc="MUL: OUT := IN1 * IN2.")
DIV = _box("DIV", "DIV", ("IN1", "IN2"), ("OUT",), "EN", "ENO", None, True,
           "DIV: OUT := IN1 / IN2 (Real division; ENO is FALSE and OUT is left alone for IN2 = 0).")
MIN = _box("MIN", "MIN", ("IN1", "IN2"), ("OUT",), "EN", "ENO", None, True, "MIN: OUT := the smaller input.")
MAX = _box("MAX", "MAX", ("IN1", "IN2"), ("OUT",), "EN", "ENO", None, True, "MAX: OUT := the larger input.")
LIMIT = _box("LIMIT", "LIMIT", ("MN", "IN", "MX"), ("OUT",), "EN", "ENO", None, True,
             "LIMIT: OUT := IN clamped to [MN, MX] (plc.instructions.LIMIT).")
NORM_X = _box("NORM_X", "NORM_X", ("MIN", "VALUE", "MAX"), ("OUT",), "EN", "ENO", None, True,
              "NORM_X: OUT := (VALUE - MIN) / (MAX - MIN) (plc.instructions.NORM_X).")
SCALE_X = _box("SCALE_X", "SCALE_X", ("MIN", "VALUE", "MAX"), ("OUT",), "EN", "ENO", None, True,
               "SCALE_X: OUT := VALUE * (MAX - MIN) + MIN (plc.instructions.SCALE_X).")

MATH_OPS = {"ADD": "+", "SUB": "-", "MUL": "*"}
UNWIRED = {"PT": 0, "R": False, "PV": 0, "LD": False, "CD": False}
"""What a timer's or counter's input left unwired takes (IEC: PT = T#0s, R = FALSE, PV = 0)."""


class InstanceBox(Box):
    """A box around an instruction object built outside the declaration (the Modbus blocks on their port).

    `fresh` builds another instance for the program status of a replay, which
    re-runs the box on the recorded results, away from the live one.
    """

    stateful = True

    def __init__(self, name: str, instance: Any, instruction: str, inputs: tuple[str, ...],
                 outputs: tuple[str, ...], fresh: Callable[[], Any], **wiring: Operand) -> None:
        Box.__init__(self, name=name)
        self.instance, self.instruction, self.inputs, self.outputs = instance, instruction, inputs, outputs
        self._fresh = fresh
        for pin, op in wiring.items():
            if pin in inputs:
                self.pins[pin] = op
            elif pin in outputs:
                self.outs[pin] = op
            else:
                raise LadderError(f"{instruction} {name}: no pin {pin!r}")

    def make(self) -> Any:
        return self.instance

    def fresh(self) -> Any:
        return self._fresh()


def Modbus_Comm_Load(name: str, instance: Any, fresh: Callable[[], Any], **wiring: Operand) -> InstanceBox:
    """The Modbus_Comm_Load box (plc.modbus): runs while enabled, ENO goes on."""
    return InstanceBox(name, instance, "Modbus_Comm_Load", ("REQ", "PORT", "BAUD", "PARITY"),
                       ("DONE", "ERROR", "STATUS"), fresh, **wiring)


def Modbus_Master(name: str, instance: Any, fresh: Callable[[], Any], **wiring: Operand) -> InstanceBox:
    """The Modbus_Master box (plc.modbus): runs while enabled, ENO goes on."""
    return InstanceBox(name, instance, "Modbus_Master", ("REQ", "MB_ADDR", "MODE", "DATA_ADDR", "DATA_LEN",
                                                         "DATA_PTR"), ("DONE", "BUSY", "ERROR", "STATUS"),
                       fresh, **wiring)


class Calc(Box):
    """An SCL-like box: a calculation written as a Python function, as TIA allows an SCL block in LAD.

    `fn(**inputs)` returns a dict of its outputs (or a single value for one output).
    Its docstring is the box's description in the drawing. Keep these few: a network
    that is logic, not arithmetic, is contacts and coils.
    """

    def __init__(self, name: str, fn: Callable[..., Any], inputs: dict[str, Operand], outputs: dict[str, str]) -> None:
        Box.__init__(self, name=name, pins=dict(inputs), outs=dict(outputs))
        self.fn = fn
        self.inputs, self.outputs = tuple(inputs), tuple(outputs)
        self.instruction = name


# -- structure -------------------------------------------------------------------------------


class Series(Element):
    """Elements one after the other: power flows through all of them in turn."""

    kind = "series"

    def __init__(self, *items: Element) -> None:
        self.items = [_element(x) for x in items]


class Parallel(Element):
    """Branches under each other, all fed by the same power flow; what goes on is their OR."""

    kind = "parallel"

    def __init__(self, *branches: Element | tuple | list) -> None:
        if len(branches) < 2:
            raise LadderError("a parallel branch needs at least two paths")
        self.branches = [b if isinstance(b, Series) else Series(*b) if isinstance(b, (tuple, list)) else Series(b)
                         for b in branches]


class Rung(Series):
    """One rung from the left rail; `comment` is drawn above it."""

    kind = "rung"

    def __init__(self, *items: Element, comment: str = "") -> None:
        super().__init__(*items)
        self.comment = comment


def _element(x: Any) -> Element:
    if isinstance(x, Element):
        return x
    if isinstance(x, (tuple, list)):
        return Series(*x)
    raise LadderError(f"{x!r} is not a ladder element")


def walk(element: Element):
    """Every element of a rung, depth first, left to right and top to bottom."""
    yield element
    if isinstance(element, Series):
        for x in element.items:
            yield from walk(x)
    elif isinstance(element, Parallel):
        for b in element.branches:
            yield from walk(b)
