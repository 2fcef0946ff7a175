"""What a client may read and write through the doors: one set of rules for S7 and OPC UA.

Reads: with PUT/GET enabled, any byte of I, Q, M and of a data block that is not
optimised, by absolute address, as on the CPU. Writes are stricter than the CPU's,
because this bench has a tag table that says what the HMI may change: a write must
fall on whole tags that `hmi_tags.yaml` marks ``read-write``, each value must fit its
type and the tag's limits, and nothing is written in read-only mode. What passes is
a list of (tag, value) for the CPU's `queue_writes`, which checks it once more.

A refusal carries a `kind`; each door turns it into its own protocol's code.
"""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from typing import Any

from plc.comm.config import CommConfig
from plc.comm.image import Snapshot
from plc.errors import RangeError
from plc.memory import TYPES, check_value
from plc.tags import Tag, TagTable

# Refusal kinds
READ_ONLY = "read_only"      # the tag, the area or the whole door is read-only
LIMITS = "limits"            # the value does not fit the tag's type or limits
TYPE = "type"                # the value is of another data type than the tag
ADDRESS = "address"          # outside the area, an optimised DB, or part of a tag
ABSENT = "absent"            # no such area or data block
UNTAGGED = "untagged"        # storage no tag names: nothing the program expects to be written


class Refused(Exception):
    """A read or write the rules do not allow; `kind` is one of the kinds above."""

    def __init__(self, kind: str, reason: str) -> None:
        super().__init__(reason)
        self.kind, self.reason = kind, reason


@dataclass(frozen=True)
class Write:
    """One tag write that passed the rules; `old` is its value in the image it was checked against."""

    tag: str
    value: Any
    old: Any


def area_key(area: str, db: int | None) -> str:
    return f"DB{db}" if area == "DB" else area


class AccessRules:
    """The rules for one tag table and one configuration."""

    def __init__(self, tags: TagTable, config: CommConfig, read_only: bool = False) -> None:
        self.tags, self.config, self.read_only = tags, config, read_only
        self._in_byte: dict[tuple[str, int], list[Tag]] = {}
        for tag in tags:
            a = tag.location
            for b in a.bytes_span():
                self._in_byte.setdefault((a.key, b), []).append(tag)

    # -- reads --------------------------------------------------------------------

    def read(self, snapshot: Snapshot, area: str, db: int | None, start: int, size: int) -> bytes:
        """`size` bytes at `start` of the area in `snapshot`."""
        view = self._area(snapshot, area, db)
        if start < 0 or size < 0 or start + size > len(view):
            raise Refused(ADDRESS, f"{_name(area, db)} bytes {start}..{start + size - 1} outside "
                                   f"0..{len(view) - 1}")
        return bytes(view[start:start + size])

    def _area(self, snapshot: Snapshot, area: str, db: int | None) -> memoryview:
        view = snapshot.area(area_key(area, db))
        if view is None:
            raise Refused(ABSENT, f"{_name(area, db)} does not exist")
        if area == "DB" and self.config.optimised(db):
            raise Refused(ADDRESS, f"DB{db} has optimised access: no absolute addresses")
        return view

    # -- writes -------------------------------------------------------------------

    def write_bytes(self, snapshot: Snapshot, area: str, db: int | None, start: int, data: bytes) -> list[Write]:
        """The tag writes that put `data` at byte `start` of the area (an S7 byte-range write)."""
        view = self._area(snapshot, area, db)
        if start < 0 or start + len(data) > len(view):
            raise Refused(ADDRESS, f"{_name(area, db)} bytes {start}..{start + len(data) - 1} outside "
                                   f"0..{len(view) - 1}")
        self._writable_door()
        key, end = area_key(area, db), start + len(data)
        writes: dict[str, Write] = {}
        for b in range(start, end):
            owners = self._in_byte.get((key, b))
            if not owners:
                raise Refused(UNTAGGED, f"{_name(area, db)} byte {b} belongs to no tag")
            for tag in owners:
                if tag.name in writes:
                    continue
                a = tag.location
                if a.byte < start or a.byte + a.nbytes > end:
                    raise Refused(ADDRESS, f"the write covers only part of {tag.name} ({tag.address})")
                value = _decode(data, a.byte - start, tag)
                writes[tag.name] = Write(tag.name, self.check(tag.name, value), tag_value(snapshot, tag))
        return list(writes.values())

    def write_bit(self, snapshot: Snapshot, area: str, db: int | None, byte: int, bit: int, on: bool) -> Write:
        """The tag write that sets one bit (an S7 BIT write)."""
        view = self._area(snapshot, area, db)
        if not 0 <= byte < len(view):
            raise Refused(ADDRESS, f"{_name(area, db)} byte {byte} outside 0..{len(view) - 1}")
        self._writable_door()
        key = area_key(area, db)
        for tag in self._in_byte.get((key, byte), ()):
            a = tag.location
            if a.width == "X" and a.bit == bit:
                return Write(tag.name, self.check(tag.name, on), tag_value(snapshot, tag))
            if a.width != "X":
                raise Refused(ADDRESS, f"bit {bit} of byte {byte} is part of {tag.name} ({tag.address})")
        raise Refused(UNTAGGED, f"{_name(area, db)} bit {byte}.{bit} belongs to no tag")

    def check(self, name: str, value: Any) -> Any:
        """`value` as tag `name` would store it, if a client may write it there."""
        self._writable_door()
        tag = self.tags.tags.get(name)
        if tag is None:
            raise Refused(ABSENT, f"no tag {name!r}")
        if tag.access != "read-write":
            raise Refused(READ_ONLY, f"{name} is read-only")
        dtype = TYPES[tag.type]
        if dtype.width == "X" and not isinstance(value, bool):
            raise Refused(TYPE, f"{name} is a Bool, not {type(value).__name__}")
        if dtype.width != "X" and isinstance(value, bool):
            raise Refused(TYPE, f"{name} is a {tag.type}, not a Bool")
        if isinstance(value, float) and not math.isfinite(value):
            raise Refused(LIMITS, f"{name}: {value} is not a finite number")
        if tag.type != "Real" and isinstance(value, float) and value != int(value):
            raise Refused(TYPE, f"{name} is a {tag.type}: {value} is not a whole number")
        try:
            stored = check_value(dtype, int(value) if tag.type != "Real" and dtype.width != "X" else value, name)
        except RangeError as exc:
            raise Refused(LIMITS, str(exc)) from None
        if (tag.min is not None and stored < tag.min) or (tag.max is not None and stored > tag.max):
            raise Refused(LIMITS, f"{name}: {stored!r} outside its limits [{tag.min}, {tag.max}]")
        return stored

    def _writable_door(self) -> None:
        if self.read_only:
            raise Refused(READ_ONLY, "this door is read-only")


def tag_value(snapshot: Snapshot, tag: Tag) -> Any:
    """The value of `tag` in `snapshot`."""
    return _decode(snapshot.area(tag.location.key), tag.location.byte, tag)


def _decode(buf: bytes | memoryview, at: int, tag: Tag) -> Any:
    """`tag`'s value from its bytes starting at `buf[at]`."""
    a = tag.location
    if a.width == "X":
        return buf[at] >> a.bit & 1 == 1
    return struct.unpack_from(TYPES[tag.type].fmt, buf, at)[0]


def _name(area: str, db: int | None) -> str:
    return f"DB{db}" if area == "DB" else {"I": "inputs", "Q": "outputs", "M": "bit memory"}.get(area, area)
