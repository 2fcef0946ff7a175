"""The five screens of the touch panel (thesis §3.6), generated from the tag table.

Each tag names its screen; its type and access choose the widget, the way the panel's
objects were chosen: a read-only Bool is a lamp, a writable Bool a switch (or a push
button if the HMI config lists it), a read-only number a display, a writable number an
entry field with the tag's limits.

Numbered families of tags (``TC1_Lower`` … ``TC4_Lower``, ``Preset1_Hz`` …) become a
table, one row per number, one column per kind, the way the panel's temperature and
velocity screens lay out one row per thermometer or preset.
"""
from __future__ import annotations

import re
from typing import Any, Sequence

from hmi.entry import tag_type, writable

SCREENS: list[tuple[str, str]] = [
    ("root", "Start"),
    ("program", "Program"),
    ("temperature", "Temperatur"),
    ("cooling", "Kylning"),
    ("velocity", "Hastighet"),
]
"""Screen id and the title on its navigation button, in the panel's order."""


def widget(tag, buttons: set[str]) -> str:
    kind, rw = tag_type(tag), writable(tag)
    if kind == "Bool":
        return ("button" if tag.name in buttons else "switch") if rw else "lamp"
    return "entry" if rw else "display"


def screens_of(tag) -> list[str]:
    screen = getattr(tag, "screen", None)
    if screen is None:
        return []
    return [screen] if isinstance(screen, str) else list(screen)


FAMILY = re.compile(r"^([A-Za-z]+?)(\d+)(_\w*)?$")
"""``<prefix><number><suffix>``: TC1_Lower, Preset3_Hz_New, Step12_Rotations."""


def short_label(tag) -> str:
    """The panel caption: the description up to its first ':' or '(' (the Swedish label, where given)."""
    text = tag.description or tag.name
    cut = re.split(r"[:(]", text, maxsplit=1)[0].strip()
    return cut.removesuffix(" button") or tag.name


def _item(t, buttons: set[str]) -> dict:
    return {"name": t.name, "label": t.description or t.name, "caption": short_label(t),
            "widget": widget(t, buttons), "type": tag_type(t), "unit": t.unit or "", "min": t.min, "max": t.max}


def _alnum(text: str) -> str:
    return "".join(c for c in text.lower() if c.isalnum() and c.isascii())


def _tables(tags: list, buttons: set[str]) -> tuple[list, list[dict]]:
    """Split a screen's tags into loose items and numbered-family tables (≥ 3 numbers)."""
    families: dict[str, dict[int, dict[str, Any]]] = {}
    for t in tags:
        m = FAMILY.match(t.name)
        if m:
            families.setdefault(m.group(1), {}).setdefault(int(m.group(2)), {})[m.group(3) or ""] = t
    grouped = {p: rows for p, rows in families.items() if len(rows) >= 3}
    loose = [t for t in tags if not (FAMILY.match(t.name) and FAMILY.match(t.name).group(1) in grouped)]
    tables = []
    for prefix, rows in grouped.items():
        suffixes: list[str] = []
        for cells in rows.values():
            suffixes += [x for x in cells if x not in suffixes]
        def header(sfx: str) -> str:
            first = next(c[sfx] for c in rows.values() if sfx in c)
            if first.description and ":" in first.description:
                return short_label(first)
            looks_like_unit = first.unit and _alnum(sfx) == _alnum(first.unit)
            return first.unit if looks_like_unit else sfx.strip("_") or prefix
        tables.append({
            "title": prefix,
            "columns": [header(x) for x in suffixes],
            "rows": [{"label": f"{prefix} {n}", "cells": [_item(cells[x], buttons) if x in cells else None
                                                          for x in suffixes]}
                     for n, cells in sorted(rows.items())],
        })
    return loose, tables


def layout(tags: Sequence[Any], buttons: set[str], can_write: bool) -> dict:
    """The page's description of every screen; `can_write` False shows entries and buttons disabled."""
    screens = []
    for sid, title in SCREENS:
        on_screen = [t for t in tags if sid in screens_of(t)]
        loose, tables = _tables(on_screen, buttons)
        screens.append({"id": sid, "title": title, "items": [_item(t, buttons) for t in loose], "tables": tables})
    return {"screens": screens, "can_write": can_write}
