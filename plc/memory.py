"""The CPU's memory: process images I and Q, bit memory M, and data blocks.

Addresses are written the S7 way: ``%I0.0``, ``%IB1``, ``%IW64``, ``%ID1000``,
``%Q0.1``, ``%M10.3``, ``%MW20``, ``%MD24``, ``%DB5.DBX0.0``, ``%DB5.DBB1``,
``%DB5.DBW2``, ``%DB5.DBD4`` (the leading ``%`` is optional). The byte layout is
big-endian as on the S7: ``%MW10`` is ``%MB10`` (high byte) and ``%MB11``, and
``%M10.0`` is the least significant bit of ``%MB10``.

Every access goes through an `Accessor`, a pair of closures compiled once per
address with `struct`, so the scan loop never parses an address.
"""
from __future__ import annotations

import re
import struct
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Callable

from plc.errors import AddressError, RangeError

AREA_SIZES: dict[str, int] = {"I": 1024, "Q": 1024, "M": 8192}
"""Default area sizes in bytes (CPU 1214C class: 1 kB process images, 8 kB M)."""

MAX_DB_BYTES = 65536


@dataclass(frozen=True)
class DataType:
    """An elementary S7 data type: its operand width, `struct` format and value range."""

    name: str
    width: str          # X (bit), B, W or D
    fmt: str | None     # big-endian struct format; None for Bool
    lo: int | float
    hi: int | float


TYPES: dict[str, DataType] = {t.name: t for t in (
    DataType("Bool", "X", None, 0, 1),
    DataType("Byte", "B", ">B", 0, 0xFF),
    DataType("Word", "W", ">H", 0, 0xFFFF),
    DataType("DWord", "D", ">I", 0, 0xFFFF_FFFF),
    DataType("Int", "W", ">h", -32768, 32767),
    DataType("DInt", "D", ">i", -2**31, 2**31 - 1),
    DataType("Real", "D", ">f", -3.402823e38, 3.402823e38),
    DataType("Time", "D", ">i", -2**31, 2**31 - 1),   # signed ms, T#-24D20H31M23S648MS..
)}

WIDTH_BYTES = {"X": 1, "B": 1, "W": 2, "D": 4}
DEFAULT_TYPE = {"X": "Bool", "B": "Byte", "W": "Word", "D": "DWord"}


@dataclass(frozen=True)
class Address:
    """A parsed S7 operand address. `area` is I, Q, M or DB (then `db` is its number)."""

    area: str
    byte: int
    width: str
    bit: int | None = None
    db: int | None = None

    @property
    def key(self) -> str:
        """The storage a `Memory` keeps this address in: ``I``, ``Q``, ``M`` or ``DB5``."""
        return self.area if self.db is None else f"DB{self.db}"

    @property
    def nbytes(self) -> int:
        return WIDTH_BYTES[self.width]

    def bytes_span(self) -> range:
        return range(self.byte, self.byte + self.nbytes)

    def __str__(self) -> str:
        if self.area == "DB":
            inner = f"DBX{self.byte}.{self.bit}" if self.width == "X" else f"DB{self.width}{self.byte}"
            return f"%DB{self.db}.{inner}"
        if self.width == "X":
            return f"%{self.area}{self.byte}.{self.bit}"
        return f"%{self.area}{self.width}{self.byte}"


_ADDRESS = re.compile(
    r"""^%?(?:
        (?P<area>[IQM])(?:(?P<w>[BWD])(?P<byte>\d+)|(?P<xbyte>\d+)\.(?P<bit>\d+))
      | DB(?P<db>\d+)\.DB(?:(?P<dbw>[BWD])(?P<dbbyte>\d+)|X(?P<dbxbyte>\d+)\.(?P<dbbit>\d+))
    )$""",
    re.VERBOSE | re.IGNORECASE,
)


@lru_cache(maxsize=4096)
def parse_address(text: str) -> Address:
    """Parse an S7 address such as ``%MW20`` or ``%DB5.DBX0.0``; raises `AddressError`."""
    m = _ADDRESS.match(text.strip()) if isinstance(text, str) else None
    if m is None:
        raise AddressError(
            f"{text!r} is not an S7 address (expected e.g. %I0.0, %IW64, %MD24, %DB5.DBW2)")
    g = m.groupdict()
    if g["area"]:
        area, db = g["area"].upper(), None
        width = (g["w"] or "X").upper()
        byte = int(g["byte"] if g["w"] else g["xbyte"])
        bit = None if g["w"] else int(g["bit"])
    else:
        area, db = "DB", int(g["db"])
        width = (g["dbw"] or "X").upper()
        byte = int(g["dbbyte"] if g["dbw"] else g["dbxbyte"])
        bit = None if g["dbw"] else int(g["dbbit"])
        if not 1 <= db <= 65535:
            raise AddressError(f"{text!r}: data block number {db} outside 1..65535")
    if bit is not None and bit > 7:
        raise AddressError(f"{text!r}: bit number {bit} outside 0..7")
    return Address(area, byte, width, bit, db)


def check_type(address: Address, type_name: str, label: str = "") -> DataType:
    """The `DataType` named `type_name`, if it fits the address's width."""
    dtype = TYPES.get(type_name)
    if dtype is None:
        raise AddressError(f"{label or address}: unknown type {type_name!r} "
                           f"(expected one of {', '.join(TYPES)})")
    if dtype.width != address.width:
        raise AddressError(f"{label or address}: type {type_name} needs a "
                           f"{_WIDTH_NAMES[dtype.width]} address, {address} is a "
                           f"{_WIDTH_NAMES[address.width]}")
    return dtype


_WIDTH_NAMES = {"X": "bit", "B": "byte", "W": "word", "D": "double-word"}
_BOOL: dict[Any, int] = {True: 1, False: 0}   # 1 and 0 hash equal to True and False


@dataclass(frozen=True)
class Accessor:
    """Compiled read and range-checked write of one address as one type."""

    address: Address
    dtype: DataType
    get: Callable[[], Any]
    set: Callable[[Any], None]


class Memory:
    """The byte areas of one CPU. `data_blocks` maps DB number to size in bytes."""

    def __init__(self, sizes: dict[str, int] | None = None,
                 data_blocks: dict[int, int] | None = None) -> None:
        sizes = {**AREA_SIZES, **(sizes or {})}
        self.areas: dict[str, bytearray] = {k: bytearray(n) for k, n in sizes.items()}
        for number, size in (data_blocks or {}).items():
            self.add_data_block(number, size)

    def add_data_block(self, number: int, size: int) -> None:
        if not 1 <= number <= 65535 or not 0 < size <= MAX_DB_BYTES:
            raise AddressError(f"DB{number} of {size} bytes: number must be 1..65535, "
                               f"size 1..{MAX_DB_BYTES}")
        self.areas[f"DB{number}"] = bytearray(size)

    def area(self, key: str) -> bytearray:
        try:
            return self.areas[key]
        except KeyError:
            raise AddressError(f"no memory area {key} (data blocks here: "
                               f"{', '.join(k for k in self.areas if k.startswith('DB')) or 'none'})") from None

    def check(self, address: Address, label: str = "") -> None:
        """Raise `AddressError` unless the whole operand lies inside its area."""
        buf = self.area(address.key)
        if address.byte + address.nbytes > len(buf):
            raise AddressError(f"{label or address}: {address} lies outside {address.key} "
                               f"(bytes 0..{len(buf) - 1})")

    def accessor(self, address: Address | str, type_name: str | None = None,
                 label: str = "") -> Accessor:
        """Compile the read and write of `address` as `type_name` (default: by width)."""
        addr = parse_address(address) if isinstance(address, str) else address
        dtype = check_type(addr, type_name or DEFAULT_TYPE[addr.width], label)
        self.check(addr, label)
        get, set_ = _compile(self.areas[addr.key], addr, dtype, label or str(addr))
        return Accessor(addr, dtype, get, set_)

    def read(self, address: Address | str, type_name: str | None = None) -> Any:
        return self.accessor(address, type_name).get()

    def write(self, address: Address | str, value: Any, type_name: str | None = None) -> None:
        self.accessor(address, type_name).set(value)

    def snapshot(self) -> dict[str, bytes]:
        return {k: bytes(v) for k, v in self.areas.items()}


def _compile(buf: bytearray, addr: Address, dtype: DataType, label: str):
    off = addr.byte

    def refuse(value: Any) -> RangeError:
        return RangeError(f"{label}: {value!r} does not fit {dtype.name} ({dtype.lo}..{dtype.hi})")

    if dtype.width == "X":
        mask = 1 << addr.bit
        keep = 0xFF ^ mask

        def get_bit() -> bool:
            return buf[off] & mask != 0

        def set_bit(value: Any) -> None:
            try:
                on = _BOOL[value]
            except (KeyError, TypeError):
                raise refuse(value) from None
            if on:
                buf[off] |= mask
            else:
                buf[off] &= keep
        return get_bit, set_bit

    st = struct.Struct(dtype.fmt)
    unpack_from, pack_into = st.unpack_from, st.pack_into

    def get() -> Any:
        return unpack_from(buf, off)[0]

    def set_(value: Any) -> None:
        try:
            pack_into(buf, off, value)
        except (struct.error, OverflowError, TypeError):
            raise refuse(value) from None
    return get, set_


def check_value(dtype: DataType, value: Any, label: str) -> Any:
    """`value` as `dtype` stores it (a plain bool, int or float); `RangeError` if it does not fit."""
    if dtype.width == "X":
        try:
            return bool(_BOOL[value])
        except (KeyError, TypeError):
            pass
    else:
        try:
            return struct.unpack(dtype.fmt, struct.pack(dtype.fmt, value))[0]
        except (struct.error, OverflowError, TypeError):
            pass
    raise RangeError(f"{label}: {value!r} does not fit {dtype.name} ({dtype.lo}..{dtype.hi})")
