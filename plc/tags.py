"""The tag table: symbolic names for addresses, as the HMI and the program use them.

Read from YAML (``hmi_tags.yaml``)::

    data_blocks:          # optional: DB number -> size in bytes; otherwise sized by its tags
      5: 64
    tags:
      - name: Drum_Count
        address: "%ID1000"
        type: DInt
        access: read        # or read-write: what the HMI may do
        unit: rev
        min: 0
        max: 100000
        screen: Program
        description: HSC1, once-per-revolution pulses
        retain: false

A bad file is refused with its name, the line and the field: unknown type or
field, duplicate name, address malformed or outside its area, type that does not
fit the address width, and two tags sharing storage (overlapping bytes, or the
same bit; neighbouring bits of one byte are fine).
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Iterator, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from plc.errors import AddressError
from plc.memory import AREA_SIZES, MAX_DB_BYTES, TYPES, Accessor, Address, Memory, check_type, parse_address
from plc.yamlfile import YamlDoc

TypeName = Literal["Bool", "Byte", "Word", "DWord", "Int", "DInt", "Real", "Time"]


class Tag(BaseModel):
    """One row of the tag table."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str = Field(min_length=1, max_length=128)
    address: str
    type: TypeName
    access: Literal["read", "read-write"] = "read"
    unit: str | None = None
    min: float | None = None
    max: float | None = None
    screen: str | list[str] | None = None
    description: str | None = None
    retain: bool = False

    @field_validator("name")
    @classmethod
    def _name(cls, v: str) -> str:
        if v != v.strip() or v.startswith("%"):
            raise ValueError("a tag name has no surrounding blanks and does not start with %")
        return v

    @field_validator("address")
    @classmethod
    def _address(cls, v: str) -> str:
        try:
            return str(parse_address(v))
        except AddressError as exc:
            raise ValueError(str(exc)) from None

    @model_validator(mode="after")
    def _limits(self) -> "Tag":
        if self.min is not None and self.max is not None and self.min > self.max:
            raise ValueError(f"min {self.min} is above max {self.max}")
        return self

    @property
    def location(self) -> Address:
        return parse_address(self.address)


class _File(BaseModel):
    model_config = ConfigDict(extra="forbid")

    data_blocks: dict[int, int] = Field(default_factory=dict)
    tags: list[Any]


class TagTable:
    """Tags by name. `load` and `from_text` check a file's tags against each other and
    against the memory layout; the constructor takes tags as given (a program's own table)."""

    def __init__(self, tags: list[Tag], data_blocks: dict[int, int] | None = None,
                 file: str = "<tags>") -> None:
        self.file = file
        self.tags: dict[str, Tag] = {t.name: t for t in tags}
        self.data_blocks = dict(data_blocks or {})
        for t in tags:
            a = t.location
            if a.db is not None and a.db not in (data_blocks or {}):
                end = a.byte + a.nbytes
                self.data_blocks[a.db] = max(self.data_blocks.get(a.db, 0), end)

    @classmethod
    def load(cls, path: str | Path) -> "TagTable":
        return cls._from_doc(YamlDoc.load(path))

    @classmethod
    def from_text(cls, text: str, file: str = "<string>") -> "TagTable":
        return cls._from_doc(YamlDoc(text, file))

    @classmethod
    def _from_doc(cls, doc: YamlDoc) -> "TagTable":
        if not isinstance(doc.data, dict):
            raise doc.error((), "expected a mapping with a 'tags:' list at the top")
        top = doc.validate(_File, doc.data)
        for number, size in top.data_blocks.items():
            if not 1 <= number <= 65535 or not 0 < size <= MAX_DB_BYTES:
                raise doc.error(("data_blocks", number), f"DB{number}: {size} bytes; expected "
                                f"number 1..65535 and size 1..{MAX_DB_BYTES}", "data_blocks")
        tags: list[Tag] = []
        names: dict[str, int] = {}
        owners: dict[tuple[str, int], Any] = {}   # (area, byte) -> tag name, or {bit: name}
        for i, raw in enumerate(top.tags):
            loc = ("tags", i)
            if not isinstance(raw, dict):
                raise doc.error(loc, "each tag is a mapping (name, address, type, ...)")
            tag = doc.validate(Tag, raw, loc)
            if tag.name in names:
                raise doc.error(loc + ("name",), f"duplicate tag name {tag.name!r} "
                                f"(first defined on line {names[tag.name]})", "name")
            names[tag.name] = doc.line(loc)
            addr = tag.location
            try:
                check_type(addr, tag.type, tag.name)
            except AddressError as exc:
                raise doc.error(loc + ("type",), str(exc), "type") from None
            size = (top.data_blocks.get(addr.db, MAX_DB_BYTES) if addr.db is not None
                    else AREA_SIZES[addr.area])
            if addr.byte + addr.nbytes > size:
                raise doc.error(loc + ("address",), f"{tag.name}: {addr} lies outside "
                                f"{addr.key} (bytes 0..{size - 1})", "address")
            if tag.retain and addr.area not in ("M", "DB"):
                raise doc.error(loc + ("retain",), "only M and DB tags can be retentive", "retain")
            for bound in ("min", "max"):
                v = getattr(tag, bound)
                dt = TYPES[tag.type]
                if v is not None and not dt.lo <= v <= dt.hi:
                    raise doc.error(loc + (bound,), f"{bound} {v} outside the range of "
                                    f"{tag.type} ({dt.lo}..{dt.hi})", bound)
            clash = _claim(owners, tag, addr)
            if clash is not None:
                raise doc.error(loc + ("address",), f"{tag.name} at {addr} shares storage "
                                f"with {clash} (line {names[clash]})", "address")
            tags.append(tag)
        return cls(tags, top.data_blocks, doc.file)

    def __getitem__(self, name: str) -> Tag:
        return self.tags[name]

    def __contains__(self, name: object) -> bool:
        return name in self.tags

    def __iter__(self) -> Iterator[Tag]:
        return iter(self.tags.values())

    def __len__(self) -> int:
        return len(self.tags)

    def memory(self, sizes: dict[str, int] | None = None) -> Memory:
        """A fresh `Memory` with the areas and the data blocks this table needs."""
        return Memory(sizes, self.data_blocks)

    def accessor(self, memory: Memory, name: str) -> Accessor:
        """Compile access to a tag by name, or to a raw ``%`` address by its width."""
        if name.startswith("%"):
            return memory.accessor(name)
        try:
            tag = self.tags[name]
        except KeyError:
            raise KeyError(f"no tag {name!r} in {self.file}") from None
        return memory.accessor(tag.location, tag.type, name)


def _claim(owners: dict, tag: Tag, addr: Address) -> str | None:
    """Record `tag`'s storage; return the name of a tag already holding any of it."""
    if addr.width == "X":
        slot = owners.setdefault((addr.key, addr.byte), {})
        if isinstance(slot, str):
            return slot
        if addr.bit in slot:
            return slot[addr.bit]
        slot[addr.bit] = tag.name
        return None
    for b in addr.bytes_span():
        slot = owners.get((addr.key, b))
        if slot:
            return slot if isinstance(slot, str) else next(iter(slot.values()))
    for b in addr.bytes_span():
        owners[(addr.key, b)] = tag.name
    return None


class Symbols:
    """Read and write tags (or ``%`` addresses) by name, with compiled accessors."""

    def __init__(self, tags: TagTable, memory: Memory) -> None:
        self.tags, self.memory = tags, memory
        self._acc: dict[str, Accessor] = {}

    def accessor(self, name: str) -> Accessor:
        acc = self._acc.get(name)
        if acc is None:
            acc = self._acc[name] = self.tags.accessor(self.memory, name)
        return acc

    def __getitem__(self, name: str) -> Any:
        return self.accessor(name).get()

    def __setitem__(self, name: str, value: Any) -> None:
        self.accessor(name).set(value)
