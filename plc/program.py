"""The user program: networks in order, like the networks of one cyclic OB.

A network is a small class with a `number`, a `title` and `run(s)`. Stateful
instructions (timers, edges, counters) are created in its ``__init__`` and called
in `run`, like instance data blocks that live as long as the program. `prepare(s)`
is called once at STARTUP with the context the network will run on, for work that
must not fall into a cycle (a ladder network compiles its rungs there).
"""
from __future__ import annotations

from typing import Iterable, Sequence

from plc.errors import PLCError


class Network:
    """One network of the cyclic block. Subclasses set `number`, `title` and `run`."""

    number: int = 0
    title: str = ""

    def run(self, s) -> None:
        raise NotImplementedError(f"network {self.number} has no run()")

    def prepare(self, s) -> None:
        """Called at STARTUP, before the first cycle, with the context `run` will get."""

    def __repr__(self) -> str:
        return f"<Network {self.number} {self.title!r}>"


class Program:
    """The cyclic networks (OB1), an optional startup block (OB100) and time-error block (OB80).

    `startup` and `time_error` are a `Network` or a list of them. The time-error block
    sees the event in ``s.event`` (``{"kind": "time_error", "cycle_ns": ..., "max_ns": ...}``).
    """

    def __init__(self, networks: Iterable[Network], startup: Network | Sequence[Network] | None = None,
                 time_error: Network | Sequence[Network] | None = None) -> None:
        self.networks: tuple[Network, ...] = tuple(networks)
        self.startup: tuple[Network, ...] = _block(startup)
        self.time_error: tuple[Network, ...] = _block(time_error)
        seen: set[int] = set()
        for net in self.networks:
            if not callable(getattr(net, "run", None)):
                raise PLCError(f"{net!r} is not a network (it has no run(s))")
            if net.number in seen:
                raise PLCError(f"two networks numbered {net.number}")
            seen.add(net.number)

    def __len__(self) -> int:
        return len(self.networks)


def _block(part: Network | Sequence[Network] | None) -> tuple[Network, ...]:
    if part is None:
        return ()
    if isinstance(part, Network) or callable(getattr(part, "run", None)):
        return (part,)
    return tuple(part)
