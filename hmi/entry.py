"""Server-side checks of a value a user wants to write: access, type and limits.

The page checks too, for a quick message, but only this decides: a value that fails
here is refused with a reason and never reaches the PLC.
"""
from __future__ import annotations

import math

# Value ranges of the S7 elementary types (Time is a DInt of milliseconds).
TYPE_RANGE: dict[str, tuple[int, int]] = {
    "Byte": (0, 0xFF),
    "Word": (0, 0xFFFF),
    "DWord": (0, 0xFFFF_FFFF),
    "Int": (-(2**15), 2**15 - 1),
    "DInt": (-(2**31), 2**31 - 1),
    "Time": (-(2**31), 2**31 - 1),
}


class EntryRefused(ValueError):
    """The entry is not written; the message says why, for the operator."""


def writable(tag) -> bool:
    return str(getattr(tag.access, "value", tag.access)) == "read-write"


def tag_type(tag) -> str:
    return str(getattr(tag.type, "value", tag.type))


def parse_entry(tag, raw) -> bool | int | float:
    """The value to write to `tag` from what the page sent (`raw`), or EntryRefused."""
    if not writable(tag):
        raise EntryRefused(f"{tag.name} is read-only")
    kind = tag_type(tag)
    if kind == "Bool":
        if isinstance(raw, bool):
            return raw
        if isinstance(raw, str) and raw.strip().lower() in ("true", "1", "false", "0"):
            return raw.strip().lower() in ("true", "1")
        if isinstance(raw, int) and raw in (0, 1):
            return bool(raw)
        raise EntryRefused(f"{tag.name}: expected true or false, got {raw!r}")
    value = _number(tag, raw, integer=kind in TYPE_RANGE)
    if kind in TYPE_RANGE:
        lo, hi = TYPE_RANGE[kind]
        if not lo <= value <= hi:
            raise EntryRefused(f"{tag.name}: {value} does not fit a {kind} ({lo} … {hi})")
    unit = f" {tag.unit}" if getattr(tag, "unit", None) else ""
    if tag.min is not None and value < tag.min:
        raise EntryRefused(f"{tag.name}: {value}{unit} is below the lower limit {tag.min}{unit}")
    if tag.max is not None and value > tag.max:
        raise EntryRefused(f"{tag.name}: {value}{unit} is above the upper limit {tag.max}{unit}")
    return value


def _number(tag, raw, integer: bool) -> int | float:
    if isinstance(raw, bool):
        raise EntryRefused(f"{tag.name}: expected a number, got {raw!r}")
    if isinstance(raw, str):
        text = raw.strip().replace(",", ".")  # a Swedish keyboard types 12,5
        try:
            raw = float(text) if any(c in text for c in ".eE") or not integer else int(text)
        except ValueError:
            raise EntryRefused(f"{tag.name}: expected a number, got {raw!r}") from None
    if not isinstance(raw, (int, float)) or not math.isfinite(raw):
        raise EntryRefused(f"{tag.name}: expected a finite number, got {raw!r}")
    if integer:
        if float(raw) != int(raw):
            raise EntryRefused(f"{tag.name}: expected a whole number, got {raw!r}")
        return int(raw)
    return float(raw)
