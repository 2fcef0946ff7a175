"""Program status: the power flow through every element of a network, and the values at its boxes.

`evaluate` walks the declaration the way the compiled code runs it, but visits
every element, also those no power reaches (TIA shows them all), and records per
element the power flow coming in and going on, and the value of each operand and
box pin. It runs in one of two ways:

- ``execute=True``: it *is* an interpreter of the rungs: boxes are called, coils
  written, on whatever context it is given. The replay uses it on the recorded
  values of a network's earlier runs to bring fresh box instances to the state of
  the scan being viewed (`replay_status`), and the tests use it as the reference
  the compiler is checked against;
- ``execute=False``: it only looks: boxes show their instances' outputs, and
  writes go to a scratch overlay. The live HMI uses it on a running network.
"""
from __future__ import annotations

import math
import operator
from dataclasses import dataclass, field
from typing import Any, Callable

from plc.instructions import LIMIT, NORM_X, OUT_RANGE as out_range, SCALE_X
from plc.ladder.compiler import wrapper
from plc.ladder.elements import (
    CMP, IN_RANGE, MATH_OPS, NC, NO, NOT, OUT_RANGE, SYSTEM, UNWIRED, Box, Calc, Coil, InstanceBox, N, NCoil, P,
    Parallel, PCoil, R, S, Series, operand_kind, operand_text,
)

_CMP = {"==": operator.eq, "<>": operator.ne, ">": operator.gt, ">=": operator.ge, "<": operator.lt, "<=": operator.le}
_PURE = {"LIMIT": LIMIT, "NORM_X": NORM_X, "SCALE_X": SCALE_X}


@dataclass
class Status:
    """What the drawing needs: per element id the power in and out, and the values it shows."""

    flow: dict[str, tuple[bool, bool]] = field(default_factory=dict)
    values: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Per element id: operand or pin name -> value."""
    error: str | None = None

    def as_json(self) -> dict:
        return {"flow": {k: list(v) for k, v in self.flow.items()},
                "values": {k: {p: _jsonable(v) for p, v in vals.items()} for k, vals in self.values.items()},
                "error": self.error}


def _jsonable(v):
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    return v if isinstance(v, (bool, int, float, str)) or v is None else repr(v)


class Overlay:
    """A context that reads through `read` and keeps its writes to itself (the live view's scratch)."""

    def __init__(self, read: Callable[[str], Any], now_ns: int = 0) -> None:
        self._read, self.writes = read, {}
        self.now_ns, self.now_ms = now_ns, now_ns // 1_000_000
        self.first_scan = self.initial_call = False

    def __getitem__(self, name: str) -> Any:
        return self.writes[name] if name in self.writes else self._read(name)

    def __setitem__(self, name: str, value: Any) -> None:
        self.writes[name] = value

    def external(self, key: str, poll):
        return None


class _Eval:
    def __init__(self, net, ctx, instances, statics, execute: bool) -> None:
        self.net, self.s, self.instances, self.statics, self.execute = net, ctx, instances, statics, execute
        self.status = Status()

    def get(self, op):
        kind = operand_kind(op)
        if kind == "const":
            return getattr(op, "value", op)
        if kind == "tag":
            return self.s[op]
        if kind == "local":
            return self.statics[self.net.local_index(op)]
        if kind == "member":
            box, pin = op[1:].split(".", 1)
            return getattr(self.instances[box], pin)
        if kind == "system":
            return getattr(self.s, SYSTEM[op])
        return self.s[op.template.format(self.get(op.index) + op.offset)]

    def set(self, op, value) -> None:
        kind = operand_kind(op)
        if kind == "local":
            self.statics[self.net.local_index(op)] = value
        elif kind == "indexed":
            self.s[op.template.format(self.get(op.index) + op.offset)] = value
        else:
            self.s[op] = value

    def note(self, el, rin: bool, rout: bool, **values) -> bool:
        self.status.flow[el.id] = (bool(rin), bool(rout))
        if values:
            self.status.values[el.id] = values
        return rout

    def series(self, items, rin: bool) -> bool:
        for el in items:
            rin = self.element(el, rin)
        return rin

    def element(self, el, rin: bool) -> bool:
        if isinstance(el, (NO, NC)):
            v = self.get(el.op)
            out = rin and (bool(v) if isinstance(el, NO) else not v)
            return self.note(el, rin, out, **{operand_text(el.op): v})
        if isinstance(el, NOT):
            return self.note(el, rin, not rin)
        if isinstance(el, CMP):
            a, b = self.get(el.IN1), self.get(el.IN2)
            return self.note(el, rin, rin and _CMP[el.op](a, b), IN1=a, IN2=b)
        if isinstance(el, (IN_RANGE, OUT_RANGE)):
            lo, v, hi = self.get(el.MIN), self.get(el.VAL), self.get(el.MAX)
            test = lo <= v <= hi if isinstance(el, IN_RANGE) else out_range(lo, v, hi)
            return self.note(el, rin, rin and test, MIN=lo, VAL=v, MAX=hi)
        if isinstance(el, (P, N)):
            clk, m = self.get(el.op), self.get(el.M)
            edge = clk and not m if isinstance(el, P) else m and not clk
            if self.execute:
                self.set(el.M, bool(clk))
            return self.note(el, rin, bool(rin and edge), **{operand_text(el.op): clk})
        if isinstance(el, Coil):
            self.set(el.op, bool(rin))
            return self.note(el, rin, rin)
        if isinstance(el, (S, R)):
            if rin:
                self.set(el.op, isinstance(el, S))
            return self.note(el, rin, rin, **{operand_text(el.op): self.get(el.op)})
        if isinstance(el, (PCoil, NCoil)):
            m = self.get(el.M)
            self.set(el.op, bool(rin and not m) if isinstance(el, PCoil) else bool(m and not rin))
            self.set(el.M, bool(rin))
            return self.note(el, rin, rin)
        if isinstance(el, Box):
            return self.box(el, rin)
        if isinstance(el, Parallel):
            outs = [self.series(b.items, rin) for b in el.branches]
            return self.note(el, rin, any(outs))
        if isinstance(el, Series):
            return self.series(el.items, rin)
        raise TypeError(f"{el!r} is not a ladder element")

    def box(self, el: Box, rin: bool) -> bool:
        pins = {}
        if isinstance(el, InstanceBox):
            inst = self.instances[el.name]
            if rin:
                pins = {p: self.get(op) for p, op in el.pins.items()}
                if self.execute:
                    inst(self.s, **pins)
                for pin, op in el.outs.items():
                    self.set(op, getattr(inst, pin))
            outs = {pin: getattr(inst, pin) for pin in el.outputs}
            return self.note(el, rin, rin, EN=rin, **pins, **outs)
        if el.stateful:
            inst = self.instances[el.name]
            pins = {p: self.get(el.pins[p]) if p in el.pins else UNWIRED[p] for p in el.inputs}
            q = inst(self.s, rin, *pins.values()) if self.execute else getattr(inst, el.flow_out)
            outs = {pin: getattr(inst, pin) for pin in el.outputs}
            for pin, op in el.outs.items():
                self.set(op, outs[pin])
            return self.note(el, rin, q, **{el.flow_pin: rin}, **pins, **outs)
        if not rin:
            return self.note(el, rin, rin, EN=False)
        pins = {p: self.get(op) for p, op in el.pins.items()}
        result = self.compute(el, pins)
        if result is _SKIP:                               # DIV by 0: OUT left alone, ENO FALSE
            return self.note(el, rin, False, EN=True, **pins)
        outs = result if isinstance(result, dict) else {el.outputs[0]: result}
        for pin, op in el.outs.items():
            if pin in outs:
                self.set(op, outs[pin])
        return self.note(el, rin, rin, EN=True, **pins, **outs)

    def compute(self, el: Box, pins: dict):
        if isinstance(el, Calc):
            return el.fn(**pins)
        name = el.instruction
        if name == "MOVE":
            return pins["IN"]
        if name in MATH_OPS:
            a, b = pins["IN1"], pins["IN2"]
            v = a + b if name == "ADD" else a - b if name == "SUB" else a * b
            return wrapper(el.type_name)(v) if el.type_name is not None else v
        if name == "DIV":
            return pins["IN1"] / pins["IN2"] if pins["IN2"] != 0 else _SKIP
        if name in ("MIN", "MAX"):
            return (min if name == "MIN" else max)(pins["IN1"], pins["IN2"])
        return _PURE[name](**pins)


_SKIP = object()


def evaluate(net, ctx, instances: dict[str, Any] | None = None, statics: list | None = None,
             execute: bool = False, strict: bool = False) -> Status:
    """Walk every rung of `net` on `ctx`; see the module docstring. Defaults: the network's own
    instances and a copy of its locals (so looking never changes the running network).
    An error in a rung ends the walk and is kept in `Status.error`, or raised with `strict`."""
    ev = _Eval(net, ctx, net.instances if instances is None else instances,
               list(net.statics) if statics is None else statics, execute)
    try:
        for rung in net.rungs:
            ev.series(rung.items, True)
    except Exception as exc:                      # a value the rung cannot take: show how far it got
        if strict:
            raise
        ev.status.error = f"{type(exc).__name__}: {exc}"
    return ev.status


def fresh_instances(net) -> dict[str, Any]:
    """New instances of the network's boxes, away from the running ones."""
    return {name: box.fresh() for name, box in net.boxes.items()}


def horizon_ns(net) -> int:
    """How far back a replay re-runs a network so its boxes reach the viewed scan's state:
    the longest constant timer PT, and 4 s for a Modbus request (3 x RESP_TO and the wire)."""
    longest = 0
    for box in net.boxes.values():
        if isinstance(box, InstanceBox):
            longest = max(longest, 4_000_000_000)
        else:
            pt = box.pins.get("PT", 0)
            pt = getattr(pt, "value", pt)
            if isinstance(pt, (int, float)):
                longest = max(longest, int(pt) * 1_000_000)
    return longest
