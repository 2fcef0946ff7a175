"""Ladder-level mutants: what mutmut cannot change in a ladder declaration (docs/program.md, "Mutation testing").

mutmut 3 mutates the code inside functions. In a network declared as rungs, the
decisive parts are data it leaves alone: a compare contact's operator is a string
(``CMP("#t", ">=", "#arm")``), and a timer's preset or a hysteresis is a module
constant (``PULSE_MS = 500``) that reaches the rung as a `Const`. This script makes
those mutants on the built declarations themselves, one per run:

- a compare contact's operator to its neighbour (``>`` and ``>=``, ``<`` and ``<=``, ``==`` and ``<>``);
- a number on a box pin or a compare that comes from a module constant: plus one, and times ten
  (a number written inside the declaring function is mutmut's);
- a normally open contact to a normally closed one and back, a set coil to a reset coil and back
  (``--contacts``: there are about 400, so they are not part of the default run).

Each mutant runs the mutation test selection (``[tool.mutmut]`` in pyproject.toml) in a
fresh process, stopping at the first failure::

    python tests/program/ladder_mutants.py            # all; prints one line per mutant and the score
    python tests/program/ladder_mutants.py --list     # the mutants, without running them
    python tests/program/ladder_mutants.py --contacts # also the contacts and coils
    python tests/program/ladder_mutants.py 22:1.2:number:x10   # one, with pytest's output
"""
from __future__ import annotations

import os
import subprocess
import sys
import time
import tomllib
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
ENV = "CAMDRUM_LADDER_MUTANT"
NEIGHBOUR = {">": ">=", ">=": ">", "<": "<=", "<=": "<", "==": "<>", "<>": "=="}


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _value(op):
    return getattr(op, "value", op)


def _changed(op, how: str):
    """The operand `op` (a number or a `Const`) with its value changed `how` ('+1' or 'x10')."""
    from plc.ladder import Const

    v = _value(op)
    new = v + 1 if how == "+1" else v * 10
    if isinstance(v, int):
        new = int(new)
    return replace(op, value=new) if isinstance(op, Const) else new


def module_constants(net) -> list:
    """The numbers and `Const`s the network's module defines at its top level (what mutmut cannot mutate)."""
    g = vars(sys.modules[type(net).__module__])
    found = [v for k, v in g.items() if k.isupper() and not k.startswith("_")]
    found += [x for v in found if isinstance(v, tuple) for x in v]
    return [v for v in found if _number(_value(v))]


def points(net, contacts: bool = False):
    """The mutation points of a built network: (element id, kind, change, what it was)."""
    from plc.ladder import CMP, IN_RANGE, NC, NO, OUT_RANGE, R, S, Box
    from plc.ladder.elements import walk

    constants = module_constants(net)
    named = {id(c) for c in constants} | {_value(c) for c in constants if not isinstance(_value(c), bool)}
    for rung in net.rungs:
        for el in walk(rung):
            if isinstance(el, CMP):
                yield el.id, "cmp", NEIGHBOUR[el.op], el.op
            if contacts and isinstance(el, (NO, NC)) and isinstance(el.op, str):
                yield el.id, "contact", "NC" if isinstance(el, NO) else "NO", type(el).__name__
            if contacts and type(el) in (S, R):
                yield el.id, "coil", "R" if isinstance(el, S) else "S", type(el).__name__
            if isinstance(el, (CMP, IN_RANGE, OUT_RANGE)):
                pins = {f: getattr(el, f) for f in ("IN1", "IN2", "MIN", "MAX") if hasattr(el, f)}
            elif isinstance(el, Box):
                pins = dict(el.pins)
            else:
                pins = {}
            for pin, op in pins.items():
                if _number(_value(op)) and (id(op) in named or _value(op) in named):
                    for how in ("+1", "x10") if _value(op) else ("+1",):
                        yield el.id, f"number.{pin}", how, _value(op)


def apply(net, element_id: str, kind: str, change: str) -> bool:
    """Change the element `element_id` of `net` in place; False if it has no such point (another profile)."""
    from plc.ladder import CMP, NC, NO, R, S, Box
    from plc.ladder.elements import Parallel, Series, walk

    for rung in net.rungs:
        for parent in walk(rung):
            children = parent.items if isinstance(parent, Series) else parent.branches if isinstance(parent, Parallel) else []
            for i, el in enumerate(children):
                if el.id != element_id:
                    continue
                if kind == "cmp" and isinstance(el, CMP):
                    el.op = change
                elif kind == "contact" and isinstance(el, (NO, NC)):
                    new = (NC if change == "NC" else NO)(el.op)
                    new.id = el.id
                    children[i] = new
                elif kind == "coil" and type(el) in (S, R):
                    new = (R if change == "R" else S)(el.op)
                    new.id = el.id
                    children[i] = new
                elif kind.startswith("number."):
                    pin = kind.split(".", 1)[1]
                    if isinstance(el, Box) and pin in el.pins and _number(_value(el.pins[pin])):
                        el.pins[pin] = _changed(el.pins[pin], change)
                    elif hasattr(el, pin) and _number(_value(getattr(el, pin))):
                        setattr(el, pin, _changed(getattr(el, pin), change))
                    else:
                        return False
                else:
                    return False
                return True
    return False


def install(spec: str) -> None:
    """Make every network built from now on carry the mutant `spec` ('number:id:kind:change')."""
    from plc.ladder.network import LadderNetwork

    number, element_id, kind, change = spec.split(":", 3)
    original = LadderNetwork.__init__

    def __init__(self, *args, **kwargs):
        original(self, *args, **kwargs)
        if self.number == int(number):
            apply(self, element_id, kind, change)

    LadderNetwork.__init__ = __init__


def all_mutants(contacts: bool = False) -> list[str]:
    from job.session import build_session

    sess = build_session("demo", plant="standin", actions=[])
    out, seen = [], set()
    for net in sess.cpu.program.networks:
        if not hasattr(net, "rungs"):
            continue
        for i, kind, change, was in points(net, contacts):
            # one mutant per module, change and what it was: the nine read steps, four thermometers and
            # seven presets repeat the same rungs
            key = (type(net).__module__, kind, change, was, _shape(net, i))
            if key not in seen:
                seen.add(key)
                out.append(f"{net.number}:{i}:{kind}:{change}")
    return out


def _shape(net, element_id: str) -> str:
    """The element's operands with the digits taken out (TC1_Raw and TC3_Raw have one shape)."""
    from plc.ladder.elements import walk

    el = next(e for r in net.rungs for e in walk(r) if e.id == element_id)
    return "".join(c for c in repr([str(o) for o in el.operands()]) if not c.isdigit())


def selection() -> tuple[list[str], list[str]]:
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mutmut"]
    return cfg["pytest_add_cli_args_test_selection"], cfg["pytest_add_cli_args"]


def run_one(spec: str, quiet: bool = True) -> bool:
    """True if the selection fails (the mutant is killed)."""
    tests, args = selection()
    env = {**os.environ, ENV: spec}
    cmd = [sys.executable, __file__, "--pytest", *args, *tests]
    out = subprocess.DEVNULL if quiet else None
    return subprocess.run(cmd, cwd=ROOT, env=env, stdout=out, stderr=out, timeout=900).returncode != 0


def main(argv: list[str]) -> int:
    if argv[:1] == ["--pytest"]:                 # the child: the mutant, then pytest
        import pytest

        install(os.environ[ENV])
        return pytest.main(argv[1:])
    sys.path.insert(0, str(ROOT))
    contacts = "--contacts" in argv
    argv = [a for a in argv if a != "--contacts"]
    if argv[:1] == ["--list"]:
        print("\n".join(all_mutants(contacts)))
        return 0
    if argv:
        return 0 if run_one(argv[0], quiet=False) else 1
    mutants, survived, t0 = all_mutants(contacts), [], time.monotonic()
    for k, spec in enumerate(mutants, 1):
        killed = run_one(spec)
        print(f"{k}/{len(mutants)} {'killed' if killed else 'SURVIVED'} {spec}", flush=True)
        if not killed:
            survived.append(spec)
    print(f"{len(mutants) - len(survived)}/{len(mutants)} killed in {time.monotonic() - t0:.0f} s; survived:")
    print("\n".join(survived) or "none")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
