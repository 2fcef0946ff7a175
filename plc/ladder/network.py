"""A network declared as ladder rungs: the same `Network` interface the CPU runs.

``LadderNetwork(number, title, rungs)`` makes each box's instance (its instance
DB) once, gives every local (``#name``) a slot, and compiles the rungs for the
scan context it runs on (at STARTUP, `prepare`, so no cycle pays for it; or the
first time it runs on another context): bound straight to the CPU's memory when
the context is the plain untraced one, through the context otherwise (tracing,
replay, test doubles), so a traced run records every access.
"""
from __future__ import annotations

from typing import Any, Iterable

from plc.context import ScanContext
from plc.ladder.compiler import compile_network
from plc.ladder.elements import Box, LadderError, Rung, operand_kind, walk
from plc.program import Network


class LadderNetwork(Network):
    """Rungs that run as one network. `comment` is the network comment drawn above them."""

    def __init__(self, number: int, title: str, rungs: Iterable[Rung], comment: str = "") -> None:
        self.number, self.title, self.comment = number, title, comment
        self.rungs = list(rungs)
        self.boxes: dict[str, Box] = {}
        self.instances: dict[str, Any] = {}
        self._locals: dict[str, int] = {}
        self.statics: list[Any] = []
        for k, rung in enumerate(self.rungs, start=1):
            if not isinstance(rung, Rung):
                raise LadderError(f"network {number}: item {k} is not a Rung")
            for i, el in enumerate(walk(rung)):
                el.id = f"{k}.{i}"
                if isinstance(el, Box) and el.stateful:
                    if el.name in self.boxes:
                        raise LadderError(f"network {number}, rung {k}: two boxes named {el.name!r}")
                    self.boxes[el.name] = el
                    self.instances[el.name] = el.make()
                for op in el.operands():
                    if operand_kind(op) == "local":
                        self.local_index(op)

    def local_index(self, name: str) -> int:
        i = self._locals.get(name)
        if i is None:
            i = self._locals[name] = len(self.statics)
            self.statics.append(False)
        return i

    @property
    def locals(self) -> dict[str, Any]:
        """The locals' current values, by name."""
        return {name: self.statics[i] for name, i in self._locals.items()}

    def run(self, s) -> None:
        self.prepare(s)
        self.run(s)

    def prepare(self, s) -> None:
        # The compiled function takes `run`'s place on the instance; it checks that it
        # is called with the context it was bound to, and comes back to `run` if not.
        self.run = compile_network(self, s if type(s) is ScanContext else None, bound_to=s, rebind=self._rebind)

    def _rebind(self, s) -> None:
        del self.run
        self.run(s)

    def source(self, s=None) -> str:
        """The generated Python (through the context, or bound to `s`'s memory)."""
        return compile_network(self, s).source
