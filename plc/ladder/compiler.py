"""Rungs compiled once into one Python function per network.

The generated function reads and writes operands the way the rung's power flow
goes, left to right and top to bottom, and a contact is only read when power can
still reach it: as on the CPU, the rung's result does not depend on it, and so the
trace records exactly the contacts that decided the rung. Boxes with an input of
their own (timers, counters, edges) run every scan with the power flow as that
input; MOVE, the maths and the Modbus blocks run only while enabled.

Two variants are generated from the same rungs: one that goes through the scan
context (``s["Tag"]``), used whenever the context is not the plain untraced one,
so the trace sees every access; and one bound to the CPU's memory, reading bits
and words straight from the area buffers with precompiled `struct` functions, as
`plc.context.ScanContext` does inside, but without a call per access.
"""
from __future__ import annotations

import math
import struct
from typing import Any

from plc.instructions import LIMIT, NORM_X, OUT_RANGE, SCALE_X
from plc.instructions.counters import LIMITS
from plc.instructions.hsc import wrap_dint
from plc.ladder.elements import (
    CMP, COMPARE, IN_RANGE, MATH_OPS, NC, NO, NOT, OUT_RANGE as OutRange, SYSTEM, UNWIRED, Box, Calc, Coil,
    InstanceBox, LadderError, N, NCoil, P, Parallel, PCoil, R, S, Series, operand_kind, walk,
)

_PURE = {"LIMIT": LIMIT, "NORM_X": NORM_X, "SCALE_X": SCALE_X, "OUT_RANGE": OUT_RANGE, "MIN": min, "MAX": max}


class _Gen:
    """Python source for one network; `direct` binds tags to memory slots of `ctx`."""

    def __init__(self, net, ctx=None) -> None:
        self.net, self.ctx = net, ctx
        self.direct = ctx is not None
        self.lines: list[str] = []
        self.indent = 1
        self.n = 0
        self.env: dict[str, Any] = {"L": net.statics, "_struct_error": struct.error, **_PURE}
        self._names: dict[tuple, str] = {}
        self.where = ""

    # -- names bound into the function ---------------------------------------------------

    def bind(self, key: tuple, value: Any, prefix: str) -> str:
        name = self._names.get(key)
        if name is None:
            name = self._names[key] = f"{prefix}{len(self._names)}"
            self.env[name] = value
        return name

    def tmp(self) -> str:
        self.n += 1
        return f"r{self.n}"

    def emit(self, line: str) -> None:
        self.lines.append("    " * self.indent + line)

    # -- operands ---------------------------------------------------------------------------

    def read(self, op) -> str:
        kind = operand_kind(op)
        if kind == "const":
            v = getattr(op, "value", op)
            if isinstance(v, (bool, int, str)) or isinstance(v, float) and math.isfinite(v):
                return repr(v)
            return self.bind(("k", repr(v)), v, "k")
        if kind == "system":
            return f"s.{SYSTEM[op]}"
        if kind == "local":
            return f"L[{self.net.local_index(op)}]"
        if kind == "member":
            box, pin = op[1:].split(".", 1)
            return f"{self.instance(box)}.{pin}"
        if kind == "indexed":
            return self.indexed(op)
        if not self.direct:
            return f"s[{op!r}]"
        buf, off, mask, unpack, _ = self.slot(op)
        b = self.bind(("b", id(buf)), buf, "b")
        if mask:
            return f"({b}[{off}] & {mask} != 0)"
        u = self.bind(("u", id(unpack)), unpack, "u")
        return f"{u}({b}, {off})[0]"

    def write(self, op, value: str) -> None:
        kind = operand_kind(op)
        if kind == "local":
            self.emit(f"L[{self.net.local_index(op)}] = {value}")
            return
        if kind == "indexed":
            self.emit(f"{self.indexed(op)} = {value}")
            return
        if kind != "tag":
            raise LadderError(f"{self.where}: cannot write to {op!r} (a {kind})")
        if not self.direct:
            self.emit(f"s[{op!r}] = {value}")
            return
        buf, off, mask, _, pack = self.slot(op)
        b = self.bind(("b", id(buf)), buf, "b")
        if mask:
            v = value if value.isidentifier() or value in ("True", "False") else self._materialise(value)
            if v == "True":
                self.emit(f"{b}[{off}] |= {mask}")
            elif v == "False":
                self.emit(f"{b}[{off}] &= {~mask & 0xFF}")
            else:
                self.emit(f"if {v} is True: {b}[{off}] |= {mask}")
                self.emit(f"elif {v} is False: {b}[{off}] &= {~mask & 0xFF}")
                self.emit(f"else: s[{op!r}] = {v}")
            return
        p = self.bind(("p", id(pack)), pack, "p")
        v = value if value.isidentifier() else self._materialise(value)
        self.emit("try:")
        self.emit(f"    {p}({b}, {off}, {v})")
        self.emit("except (_struct_error, OverflowError, TypeError):")
        self.emit(f"    s[{op!r}] = {v}")       # the context's checked write raises the RangeError

    def indexed(self, op) -> str:
        """The tag `op` points at, through the context: ``s[template.format(index + offset)]``."""
        t = self.bind(("t", op.template), op.template, "t")
        idx = self.read(op.index)
        return f"s[{t}.format({idx}{' + ' + str(op.offset) if op.offset else ''})]"

    def _materialise(self, expr: str) -> str:
        t = self.tmp()
        self.emit(f"{t} = {expr}")
        return t

    def slot(self, tag: str):
        try:
            return self.ctx.slot(tag)
        except Exception as exc:
            raise LadderError(f"{self.where}: {exc}") from None

    def instance(self, box_name: str) -> str:
        try:
            inst = self.net.instances[box_name]
        except KeyError:
            raise LadderError(f"{self.where}: no box named {box_name!r} in network {self.net.number}") from None
        return self.bind(("i", box_name), inst, "i")

    # -- the power flow -----------------------------------------------------------------------

    def series(self, items, rlo: str) -> str:
        """Emit the statements of `items` fed by `rlo` (an expression); return the expression handed on."""
        for el in items:
            rlo = self.element(el, rlo)
        return rlo

    def conj(self, rlo: str, term: str) -> str:
        return term if rlo == "True" else f"{rlo} and {term}"

    def element(self, el, rlo: str) -> str:
        if isinstance(el, NO):
            return self.conj(rlo, self.read(el.op))
        if isinstance(el, NC):
            return self.conj(rlo, f"not {self.read(el.op)}")
        if isinstance(el, NOT):
            return f"not ({rlo})"
        if isinstance(el, CMP):
            return self.conj(rlo, f"({self.read(el.IN1)} {COMPARE[el.op]} {self.read(el.IN2)})")
        if isinstance(el, IN_RANGE):
            return self.conj(rlo, f"({self.read(el.MIN)} <= {self.read(el.VAL)} <= {self.read(el.MAX)})")
        if isinstance(el, OutRange):
            return self.conj(rlo, f"OUT_RANGE({self.read(el.MIN)}, {self.read(el.VAL)}, {self.read(el.MAX)})")
        if isinstance(el, (P, N)):
            r = self.flow(rlo)
            clk, edge = self.tmp(), self.tmp()
            self.emit(f"{clk} = {self.read(el.op)}")
            test = f"{clk} and not {self.read(el.M)}" if isinstance(el, P) else f"{self.read(el.M)} and not {clk}"
            self.emit(f"{edge} = {test}")
            self.write(el.M, f"bool({clk})")
            return self.conj(r, edge)
        if isinstance(el, Coil):
            r = self.flow(rlo)
            self.write(el.op, r)
            return r
        if isinstance(el, (S, R)):
            r = self.flow(rlo)
            self.emit(f"if {r}:")
            self.indent += 1
            self.write(el.op, "True" if isinstance(el, S) else "False")
            self.indent -= 1
            return r
        if isinstance(el, (PCoil, NCoil)):
            r = self.flow(rlo)
            m = self.tmp()
            self.emit(f"{m} = {self.read(el.M)}")
            self.write(el.op, f"bool({r} and not {m})" if isinstance(el, PCoil) else f"bool({m} and not {r})")
            self.write(el.M, f"bool({r})")
            return r
        if isinstance(el, Box):
            return self.box(el, rlo)
        if isinstance(el, Parallel):
            return self.parallel(el, rlo)
        if isinstance(el, Series):
            return self.series(el.items, rlo)
        raise LadderError(f"{self.where}: {el!r} is not a ladder element")

    def flow(self, rlo: str) -> str:
        """The power flow as a name (a bool), evaluating the contacts before it once."""
        if rlo in ("True", "False") or rlo.isidentifier():
            return rlo
        t = self.tmp()
        self.emit(f"{t} = {rlo}")
        return t

    def parallel(self, el: Parallel, rlo: str) -> str:
        mark = len(self.lines)
        inverts = any(isinstance(x, NOT) for b in el.branches for x in walk(b))
        terms = [self.series(b.items, "True") for b in el.branches]
        if len(self.lines) == mark and not inverts:
            # contacts only: rlo and (b1 or b2 ...), one expression, short-circuited. Not with a NOT
            # in a branch: it inverts the power the branch gets, so that must be fed in first.
            return self.conj(rlo, "(" + " or ".join(f"({t})" for t in terms) + ")")
        del self.lines[mark:]
        r = self.flow(rlo)
        outs = []
        for b in el.branches:
            outs.append(self.flow(self.series(b.items, r)))
        return "(" + " or ".join(outs) + ")"

    def box(self, el: Box, rlo: str) -> str:
        r = self.flow(rlo)
        if el.enabled_only:
            eno = None
            if el.instruction == "DIV":                     # ENO is FALSE for IN2 = 0
                eno = self.tmp()
                self.emit(f"{eno} = False")
            self.emit(f"if {r}:")
            self.indent += 1
            self.enabled_box(el, eno)
            self.indent -= 1
            return eno or r
        inst = self.instance(el.name)
        args = [r] + [self.read(el.pins[p]) if p in el.pins else repr(UNWIRED[p]) for p in el.inputs]
        q = self.tmp()
        self.emit(f"{q} = {inst}(s, {', '.join(args)})")
        for pin, op in el.outs.items():
            self.write(op, f"{inst}.{pin}")
        return q

    def enabled_box(self, el: Box, eno: str | None = None) -> None:
        pins = {p: self.read(op) for p, op in el.pins.items()}
        if isinstance(el, InstanceBox):
            inst = self.instance(el.name)
            args = ", ".join(f"{p}={pins[p]}" for p in el.inputs if p in pins)
            self.emit(f"{inst}(s, {args})")
            for pin, op in el.outs.items():
                self.write(op, f"{inst}.{pin}")
            return
        if isinstance(el, Calc):
            fn = self.bind(("f", id(el.fn)), el.fn, "f")
            res = self.tmp()
            self.emit(f"{res} = {fn}({', '.join(f'{p}={v}' for p, v in pins.items())})")
            if len(el.outputs) == 1:
                self.write(el.outs[el.outputs[0]], res)
            else:
                for pin in el.outputs:
                    if pin in el.outs:
                        self.write(el.outs[pin], f"{res}[{pin!r}]")
            return
        name = el.instruction
        out = el.outs.get(el.outputs[0])
        if name == "MOVE":
            value = pins["IN"]
        elif name in MATH_OPS:
            value = f"{pins['IN1']} {MATH_OPS[name]} {pins['IN2']}"
            if el.type_name is not None:          # integer maths wraps round its type, as on the CPU
                value = f"{self.bind(('w', el.type_name), wrapper(el.type_name), 'w')}({value})"
        elif name == "DIV":
            a, b = self.tmp(), self.tmp()
            self.emit(f"{a} = {pins['IN1']}")
            self.emit(f"{b} = {pins['IN2']}")
            self.emit(f"if {b} != 0:")
            self.indent += 1
            self.emit(f"{eno} = True")
            if out is not None:
                self.write(out, f"{a} / {b}")
            self.indent -= 1
            return
        elif name in ("MIN", "MAX"):
            value = f"{name}({pins['IN1']}, {pins['IN2']})"
        else:                                            # LIMIT, NORM_X, SCALE_X: the library's functions
            value = f"{name}({', '.join(f'{p}={pins[p]}' for p in el.inputs)})"
        if out is None:
            self.emit(value)
        else:
            self.write(out, value)


def wrapper(type_name: str):
    """Two's-complement wrap into an integer type (DInt: `plc.instructions.hsc.wrap_dint`)."""
    if type_name == "DInt":
        return wrap_dint
    try:
        lo, hi = LIMITS[type_name]
    except KeyError:
        raise LadderError(f"maths type {type_name!r}; expected one of {', '.join(LIMITS)}") from None
    span = hi - lo + 1
    return lambda v: (v - lo) % span + lo


def compile_network(net, ctx=None, bound_to=None, rebind=None):
    """The network's rungs as one function ``run(s)``; with `ctx`, bound to its memory (untraced only).

    With `bound_to`, the function first checks that it is called with that context,
    and hands any other to `rebind`.
    """
    gen = _Gen(net, ctx)
    if bound_to is not None:
        gen.env["_ctx"], gen.env["_rebind"] = bound_to, rebind
        gen.emit("if s is not _ctx:")
        gen.emit("    return _rebind(s)")
    for k, rung in enumerate(net.rungs, start=1):
        gen.where = f"network {net.number}, rung {k}"
        gen.emit(f"# rung {k}")
        gen.series(rung.items, "True")
    params = ", ".join(f"{name}={name}" for name in gen.env)
    source = f"def run(s, {params}):\n" + ("\n".join(gen.lines) or "    pass") + "\n"
    namespace: dict[str, Any] = dict(gen.env)
    code = compile(source, f"<ladder network {net.number}{' direct' if ctx is not None else ''}>", "exec")
    exec(code, namespace)
    fn = namespace["run"]
    fn.source = source
    return fn
