"""High-speed counters: hardware that counts edges independent of the scan.

On the S7-1200 an HSC counts pulses in hardware; the program sees the count as a
DInt in the input area (HSC1 at ``%ID1000``) and it rolls over at the DInt limits.
Here the I/O side owns the `HSC` object: it feeds edges or pulse counts whenever
they happen, and `publish` copies the count into the input image at the
input-image read, which is when the program can see it change.
"""
from __future__ import annotations

import struct

from plc.errors import AddressError
from plc.memory import parse_address

HSC_ADDRESSES = {f"HSC{n}": f"%ID{1000 + 4 * (n - 1)}" for n in range(1, 7)}
"""Default input addresses of HSC1..HSC6 on the S7-1200: %ID1000, %ID1004, ..., %ID1020."""

_DINT = 2**32
_pack_into = struct.Struct(">i").pack_into


def wrap_dint(value: int) -> int:
    """Two's-complement wrap into DInt: 2147483647 + 1 -> -2147483648."""
    return (value + 2**31) % _DINT - 2**31


class HSC:
    """A count-up high-speed counter on rising edges of its clock input."""

    def __init__(self, name: str = "HSC1", address: str | None = None, count: int = 0) -> None:
        self.name = name
        addr = parse_address(address or HSC_ADDRESSES[name])
        if addr.area != "I" or addr.width != "D":
            raise AddressError(f"{name}: an HSC count is an input double word, not {addr}")
        self.address = addr
        self.count = wrap_dint(count)
        self._level = False

    def edge(self, level: bool) -> None:
        """Present the clock input's level; a rising edge counts one."""
        if level and not self._level:
            self.count = wrap_dint(self.count + 1)
        self._level = bool(level)

    def pulses(self, n: int = 1) -> None:
        """Count `n` rising edges that happened since the last call."""
        if n < 0:
            raise ValueError("an up-counter takes n >= 0 pulses")
        self.count = wrap_dint(self.count + n)

    def reset(self, value: int = 0) -> None:
        self.count = wrap_dint(value)

    def publish(self, image: bytearray) -> None:
        _pack_into(image, self.address.byte, self.count)
