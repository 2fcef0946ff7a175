"""Scripted HMI actions: what a technician does, and when.

An action is "at time t" (seconds of PLC time since start-up) or "at count n"
(HSC1 total, drum revolutions since start-up), and either presses a button
(the tag goes TRUE, and is released `press_ms` later, like a finger) or sets a
value. From the command line, one `--at` per action::

    --at "t=0.2s:press Init_Button"
    --at "t=30s:set TC1_Active=true"
    --at "n=120:press Stop_Button"

From a YAML file (``--actions FILE``)::

    actions:
      - {at: 0.2s, press: Init_Button}
      - {at_count: 120, press: Stop_Button}
      - {at: 30s, set: {TC1_Active: true, TC1_Upper: 60}}

Button names may drop the ``_Button`` suffix (``press Start``).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, model_validator

from plc.errors import ConfigError
from plc.yamlfile import YamlDoc

PRESS_MS = 200


class ActionError(ConfigError):
    """An action that cannot be understood: says where and what was expected."""

    field_format = " field {}:"


@dataclass(frozen=True)
class Action:
    tag: str
    value: Any
    at_ns: int | None = None
    at_count: int | None = None
    press: bool = False

    def due(self, now_ns: int, count: int) -> bool:
        if self.at_ns is not None:
            return now_ns >= self.at_ns
        return count >= self.at_count


def _seconds(text: str | float | int) -> float:
    if isinstance(text, (int, float)):
        return float(text)
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+)\s*(ms|s|min)?\s*", str(text))
    if not m:
        raise ValueError(f"{text!r} is not a time (expected e.g. 5s, 250ms, 2min)")
    scale = {"ms": 1e-3, "s": 1.0, None: 1.0, "min": 60.0}[m.group(2)]
    return float(m.group(1)) * scale


def _value(text: str) -> Any:
    low = text.strip().lower()
    if low in ("true", "on", "1"):
        return True
    if low in ("false", "off", "0"):
        return False
    try:
        return int(text)
    except ValueError:
        return float(text)


def button(name: str, known: set[str] | None = None) -> str:
    """`Start` -> `Start_Button` when the table has that and not `Start`."""
    if known is not None and name not in known and f"{name}_Button" in known:
        return f"{name}_Button"
    return name


_AT = re.compile(r"^\s*(?:(t)=(?P<t>[^:]+)|(n)=(?P<n>\d+))\s*:\s*(?P<verb>press|set)\s+(?P<rest>.+)$")


def parse_at(text: str, known: set[str] | None = None) -> Action:
    """One ``--at`` option: ``t=5s:press Start`` or ``n=100:set Count_Limit=500``."""
    m = _AT.match(text)
    if not m:
        raise ActionError(f"--at {text!r}: expected 't=<time>:press <Button>' or 'n=<count>:set <Tag>=<value>'")
    try:
        at_ns = round(_seconds(m["t"]) * 1e9) if m["t"] is not None else None
    except ValueError as e:
        raise ActionError(f"--at {text!r}: {e}") from None
    at_count = int(m["n"]) if m["n"] is not None else None
    if m["verb"] == "press":
        return Action(button(m["rest"].strip(), known), True, at_ns, at_count, press=True)
    if "=" not in m["rest"]:
        raise ActionError(f"--at {text!r}: 'set' needs <Tag>=<value>")
    tag, value = m["rest"].split("=", 1)
    return Action(tag.strip(), _value(value), at_ns, at_count)


class _Entry(BaseModel):
    model_config = ConfigDict(extra="forbid")

    at: str | float | None = None
    at_count: int | None = Field(default=None, ge=0)
    press: str | None = None
    set: dict[str, Any] | None = None

    @model_validator(mode="after")
    def _one_each(self) -> "_Entry":
        if (self.at is None) == (self.at_count is None):
            raise ValueError("give exactly one of 'at' (a time) and 'at_count' (revolutions)")
        if (self.press is None) == (self.set is None):
            raise ValueError("give exactly one of 'press' and 'set'")
        if self.at is not None:
            _seconds(self.at)
        return self


class _File(BaseModel):
    model_config = ConfigDict(extra="forbid")

    actions: list[_Entry]


def load_actions(path: str | Path, known: set[str] | None = None) -> list[Action]:
    doc = YamlDoc.load(path, ActionError)
    entries = doc.validate(_File, doc.data).actions
    out: list[Action] = []
    for e in entries:
        at_ns = round(_seconds(e.at) * 1e9) if e.at is not None else None
        if e.press is not None:
            out.append(Action(button(e.press, known), True, at_ns, e.at_count, press=True))
        else:
            out += [Action(tag, value, at_ns, e.at_count) for tag, value in e.set.items()]
    return out


class ActionRunner:
    """Feeds due actions to the CPU as HMI writes, releasing pressed buttons after `press_ms`."""

    def __init__(self, cpu, actions: list[Action], press_ms: int = PRESS_MS) -> None:
        self.cpu = cpu
        self.pending = sorted(actions, key=lambda a: (a.at_ns is None, a.at_ns or 0, a.at_count or 0))
        self.releases: list[tuple[int, str]] = []
        self.press_ns = press_ms * 1_000_000
        self.log: list[dict] = []
        for a in actions:
            if a.tag not in cpu.tags:
                raise ActionError(f"action on {a.tag!r}: no such tag in {cpu.tags.file}")

    def before_scan(self, now_ns: int, count: int) -> None:
        for t, tag in [r for r in self.releases if now_ns >= r[0]]:
            self.cpu.queue_write(tag, False)
            self.releases.remove((t, tag))
        for a in [a for a in self.pending if a.due(now_ns, count)]:
            self.pending.remove(a)
            self.cpu.queue_write(a.tag, a.value)
            self.log.append({"t_s": now_ns / 1e9, "tag": a.tag, "value": a.value, "press": a.press})
            if a.press:
                self.releases.append((now_ns + self.press_ns, a.tag))

    @property
    def done(self) -> bool:
        return not self.pending and not self.releases
