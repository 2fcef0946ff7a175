"""I/O drivers: what exchanges the process images with the outside each cycle.

A driver is anything with the two methods of `IODriver`. The CPU calls
`write_outputs` at the output-image write and `read_inputs` at the input-image
read, once per cycle each and in that order. A plant simulation, a hardware
bridge or a test stand-in all look the same to the CPU.
"""
from __future__ import annotations

from typing import Any, Iterable, Protocol

from plc.instructions.hsc import HSC
from plc.memory import Memory


class IODriver(Protocol):
    def write_outputs(self, q: bytes, now_ns: int) -> None:
        """The output image as the program left it in the previous cycle (after forces)."""

    def read_inputs(self, i: bytearray, now_ns: int) -> None:
        """Fill the input image in place (bytes the driver does not own stay as they are)."""


class NullIO:
    """No modules: outputs go nowhere, the input image is left as it is."""

    def write_outputs(self, q: bytes, now_ns: int) -> None:
        pass

    def read_inputs(self, i: bytearray, now_ns: int) -> None:
        pass


class MemoryIO:
    """Terminals held in memory, for tests and for bridges that poll from another thread.

    `set_input("%I0.3", True)` changes a terminal; the CPU sees it at its next
    input-image read. `output("%Q0.1")` is what the CPU last wrote. High-speed
    counters in `hscs` publish their counts into the input image at each read.
    """

    def __init__(self, hscs: Iterable[HSC] = (), sizes: dict[str, int] | None = None) -> None:
        self._terminals = Memory(sizes)
        self.inputs = self._terminals.areas["I"]
        self.hscs = list(hscs)
        self.output_writes = 0
        self.last_write_ns: int | None = None

    def set_input(self, address: str, value: Any, type_name: str | None = None) -> None:
        self._terminals.write(address, value, type_name)

    def output(self, address: str, type_name: str | None = None) -> Any:
        return self._terminals.read(address, type_name)

    def write_outputs(self, q: bytes, now_ns: int) -> None:
        self._terminals.areas["Q"][:] = q
        self.output_writes += 1
        self.last_write_ns = now_ns

    def read_inputs(self, i: bytearray, now_ns: int) -> None:
        i[:] = self.inputs
        for hsc in self.hscs:
            hsc.publish(i)
