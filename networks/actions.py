"""Scripted actions: what a technician (or a trainer) does, and when.

An action is due "at time t" (PLC time since the run's start-up, on the clock
the CPU runs on: virtual, or monotonic in real time) or "at count n" (HSC1
total, drum revolutions since start-up). From the command line, one `--at`
per action, ``WHEN:WHAT``::

    --at "t=0.2s:press Init"             a button: TRUE now, released 200 ms later
    --at "t=30s:set TC1_Active=true"     an HMI write to a read-write tag
    --at "t=40s:thermocouple TC1=65.5"   the thermocouple reads 65.5 °C
    --at "t=50s:break TC2 for 5s"        a broken wire on TC2 (the SM 1231 reads 32767)
    --at "t=60s:restore TC2"             the thermocouple reads the plant again
    --at "n=120:silence drive for 3s"    the drive hears requests and acts on them but never answers
    --at "t=80s:cut cable for 2s"        nothing passes either way (the drive's watchdog trips)
    --at "t=90s:restore cable"           (``restore drive`` ends a silence)
    --at "t=95s:drive trip"              the drive stops by itself: trips (a fault), ``drive local``
                                         (switched to local at its front) or ``drive stop`` (a stop
                                         from elsewhere: its run command is lost)

``for DURATION`` (thermocouple, break, silence, cut) restores by itself. From
a YAML file (``--actions FILE``), one mapping per action::

    actions:
      - {at: 0.2s, press: Init_Button}
      - {at_count: 120, press: Stop_Button}
      - {at: 30s, set: {TC1_Active: true, TC1_Upper: 60}}
      - {at: 40s, thermocouple: {TC1: 65.5}}
      - {at: 50s, break: TC2, for: 5s}
      - {at: 70s, silence: drive, for: 3s}
      - {at: 80s, cut: cable}
      - {at: 82s, restore: cable}
      - {at: 90s, drive: trip}

Button names may drop the ``_Button`` suffix (``press Start``). Every action
is checked against the tag table before the run starts, and a bad one is an
`ActionError` naming the option or the file and line, and what was expected.
"""
from __future__ import annotations

import heapq
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from pydantic import BaseModel, ConfigDict, Field, model_validator

from plc.errors import ConfigError, RangeError
from plc.memory import TYPES, check_value
from plc.tags import TagTable
from plc.yamlfile import YamlDoc

PRESS_MS = 200
THERMOCOUPLES = ("TC1", "TC2", "TC3", "TC4")
WIRE_BREAK = 32767
"""What the SM 1231 reports for a broken wire (and for overflow)."""
TC_RAW_RANGE = (-32768, 32766)
"""A thermocouple reading the module can report as a value, in 0.1 °C (32767 is the wire break)."""

VERBS = ("press", "set", "thermocouple", "break", "restore", "silence", "cut", "drive")
DRIVE_STOPS = ("trip", "local", "stop")
"""How the emulated drive can be made to stop by itself (`drive ...`)."""
RESTORABLE = (*THERMOCOUPLES, "drive", "cable")
_FIXED_TARGET = {"silence": "drive", "cut": "cable"}
_TIMED = ("thermocouple", "break", "silence", "cut")
EXPECTED = ("'t=<time>:<what>' or 'n=<count>:<what>', <what> one of: press <Button>, set <Tag>=<value>, "
            "thermocouple TC1..TC4=<°C>, break TC1..TC4, restore TC1..TC4|drive|cable, silence drive, cut cable "
            "(the last four may end in 'for <time>'), drive trip|local|stop")


class ActionError(ConfigError):
    """An action that cannot be understood: says where and what was expected."""

    field_format = " field {}:"


@dataclass(frozen=True)
class Action:
    """One scripted action; `target` is a tag, a thermocouple (TC1..TC4), "drive" or "cable"."""

    verb: str
    target: str
    value: Any = None
    at_ns: int | None = None
    at_count: int | None = None
    for_ns: int | None = None

    def due(self, since_start_ns: int, count: int) -> bool:
        if self.at_ns is not None:
            return since_start_ns >= self.at_ns
        return count >= self.at_count

    def __str__(self) -> str:
        what = {"press": f"press {self.target}", "set": f"set {self.target}={self.value}",
                "thermocouple": f"thermocouple {self.target}={self.value} °C"}.get(self.verb, f"{self.verb} {self.target}")
        return what + (f" for {self.for_ns / 1e9:g} s" if self.for_ns else "")


def seconds(text: str | float | int) -> float:
    """A duration: 5s, 250ms, 2min, or a bare number of seconds."""
    if isinstance(text, (int, float)) and not isinstance(text, bool) and text >= 0:
        return float(text)
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+)\s*(ms|s|min)?\s*", str(text))
    if not m:
        raise ValueError(f"{text!r} is not a time (expected e.g. 5s, 250ms, 2min)")
    return float(m.group(1)) * {"ms": 1e-3, "s": 1.0, None: 1.0, "min": 60.0}[m.group(2)]


def _ns(text: str | float | int) -> int:
    return round(seconds(text) * 1e9)


def button(name: str, tags: TagTable | None = None) -> str:
    """`Start` -> `Start_Button` when the table has that and not `Start`."""
    if tags is not None and name not in tags and f"{name}_Button" in tags:
        return f"{name}_Button"
    return name


def _typed(text: Any, type_name: str) -> Any:
    """A value given as text (the command line) or by YAML, as the tag's type takes it."""
    if not isinstance(text, str):
        return text
    low = text.strip().lower()
    if type_name == "Bool":
        if low in ("true", "on", "1"):
            return True
        if low in ("false", "off", "0"):
            return False
        raise ValueError(f"{text!r} is not a Bool (expected true/false, on/off, 1/0)")
    try:
        return float(low) if type_name == "Real" else int(low, 0)
    except ValueError:
        kind = "a number" if type_name == "Real" else "a whole number"
        raise ValueError(f"{text!r} is not {kind} (the tag is {type_name})") from None


def _check_tag(verb: str, tag: str, value: Any, tags: TagTable) -> Any:
    """The value as the tag will store it; ValueError saying what is wrong."""
    if tag not in tags:
        raise ValueError(f"no tag {tag!r} in {tags.file}")
    t = tags[tag]
    if t.access != "read-write":
        if tag.endswith("_Raw") and tag[:3] in THERMOCOUPLES:
            raise ValueError(f"{tag} is an input ({t.address}): the thermocouple module writes it, not the HMI; "
                             f"use 'thermocouple {tag[:3]}=<°C>' or 'break {tag[:3]}'")
        raise ValueError(f"{tag} is read-only for the HMI (the program sets it)")
    if verb == "press":
        if t.type != "Bool":
            raise ValueError(f"{tag} is not a button (it is a {t.type}); use 'set {tag}=<value>'")
        return True
    value = _typed(value, t.type)
    try:
        value = check_value(TYPES[t.type], value, tag)
    except RangeError as exc:
        raise ValueError(str(exc)) from None
    if (t.min is not None and value < t.min) or (t.max is not None and value > t.max):
        raise ValueError(f"{tag}: {value!r} is outside its limits [{t.min:g}, {t.max:g}]")
    return value


def _check_thermocouple(target: str, value: Any = None) -> float | None:
    if target not in THERMOCOUPLES:
        raise ValueError(f"{target!r} is not a thermocouple (expected one of {', '.join(THERMOCOUPLES)})")
    if value is None:
        return None
    celsius = _typed(value.strip().removesuffix("°C").removesuffix("C") if isinstance(value, str) else value, "Real")
    if isinstance(celsius, bool) or not isinstance(celsius, (int, float)):
        raise ValueError(f"{value!r} is not a temperature in °C")
    lo, hi = (v / 10 for v in TC_RAW_RANGE)
    if not lo <= celsius <= hi:
        raise ValueError(f"{celsius:g} °C does not fit the SM 1231's INT ({lo:g} .. {hi:g} °C); "
                         f"for a broken wire use 'break {target}'")
    return float(celsius)


def make_action(verb: str, target: str, value: Any, at_ns: int | None, at_count: int | None,
                for_ns: int | None, tags: TagTable | None) -> Action:
    """One action, checked; ValueError saying what is wrong."""
    target = target.strip()
    if verb not in VERBS:
        raise ValueError(f"no action {verb!r} (expected one of {', '.join(VERBS)})")
    if for_ns is not None and verb not in _TIMED:
        raise ValueError(f"'for' applies to {', '.join(_TIMED)}, not to {verb}")
    if verb == "press":
        target = button(target, tags)
        value = True
    if verb in ("press", "set"):
        if tags is not None:  # else the runner checks it against the CPU's table
            value = _check_tag(verb, target, value, tags)
    elif verb in ("thermocouple", "break"):
        value = _check_thermocouple(target, value if verb == "thermocouple" else None)
    elif verb == "restore" and target not in RESTORABLE:
        raise ValueError(f"cannot restore {target!r} (expected one of {', '.join(RESTORABLE)})")
    elif verb in _FIXED_TARGET and target != _FIXED_TARGET[verb]:
        raise ValueError(f"'{verb}' takes '{_FIXED_TARGET[verb]}', not {target!r}")
    elif verb == "drive" and target not in DRIVE_STOPS:
        raise ValueError(f"'drive' takes one of {', '.join(DRIVE_STOPS)}, not {target!r}")
    return Action(verb, target, value, at_ns, at_count, for_ns)


_AT = re.compile(r"^\s*(?:t=(?P<t>[^:]+)|n=(?P<n>\d+))\s*:\s*(?P<verb>\w+)\s*(?P<rest>.*?)\s*$")
_FOR = re.compile(r"^(?P<body>.*?)\s+for\s+(?P<for>\S+)$")


def parse_at(text: str, tags: TagTable | None = None) -> Action:
    """One ``--at`` option, e.g. ``t=5s:press Start``, ``n=100:set Count_Limit=500``, ``t=2s:cut cable for 1s``."""
    m = _AT.match(text)
    if not m:
        raise ActionError(f"--at {text!r}: expected {EXPECTED}")
    try:
        at_ns = _ns(m["t"]) if m["t"] is not None else None
        rest, for_ns = m["rest"], None
        timed = _FOR.match(rest)
        if timed:
            rest, for_ns = timed["body"], _ns(timed["for"])
        target, value = rest, None
        if m["verb"] in ("set", "thermocouple"):
            if "=" not in rest:
                raise ValueError(f"'{m['verb']}' needs <{'Tag' if m['verb'] == 'set' else 'TCn'}>=<value>")
            target, value = rest.split("=", 1)
            value = value.strip()
        if not target.strip():
            raise ValueError(f"'{m['verb']}' needs what to act on")
        return make_action(m["verb"], target, value, at_ns, int(m["n"]) if m["n"] else None, for_ns, tags)
    except ValueError as e:
        raise ActionError(f"--at {text!r}: {e}") from None


class _Entry(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True)

    at: str | float | None = None
    at_count: int | None = Field(default=None, ge=0)
    press: str | None = None
    set: dict[str, Any] | None = None
    thermocouple: dict[str, Any] | None = None
    break_: str | None = Field(default=None, alias="break")
    restore: str | None = None
    silence: str | None = None
    cut: str | None = None
    drive: str | None = None
    for_: str | float | None = Field(default=None, alias="for")

    @model_validator(mode="after")
    def _one_each(self) -> "_Entry":
        if (self.at is None) == (self.at_count is None):
            raise ValueError("give exactly one of 'at' (a time) and 'at_count' (revolutions)")
        if len(self.verbs()) != 1:
            raise ValueError(f"give exactly one of {', '.join(VERBS)}")
        for t in (self.at, self.for_):
            if t is not None:
                seconds(t)
        return self

    def verbs(self) -> list[tuple[str, Any]]:
        given = {"press": self.press, "set": self.set, "thermocouple": self.thermocouple, "break": self.break_,
                 "restore": self.restore, "silence": self.silence, "cut": self.cut, "drive": self.drive}
        return [(k, v) for k, v in given.items() if v is not None]


class _File(BaseModel):
    model_config = ConfigDict(extra="forbid")

    actions: list[_Entry]


def load_actions(path: str | Path, tags: TagTable | None = None) -> list[Action]:
    """The actions of a YAML file, checked; an error names the file, the line and the field."""
    doc = YamlDoc.load(path, ActionError)
    entries = doc.validate(_File, doc.data).actions
    out: list[Action] = []
    for i, e in enumerate(entries):
        at_ns = _ns(e.at) if e.at is not None else None
        for_ns = _ns(e.for_) if e.for_ is not None else None
        verb, arg = e.verbs()[0]
        pairs = arg.items() if isinstance(arg, dict) else [(arg, None)]
        for target, value in pairs:
            try:
                out.append(make_action(verb, str(target), value, at_ns, e.at_count, for_ns, tags))
            except ValueError as exc:
                loc = ("actions", i, verb, target) if isinstance(arg, dict) else ("actions", i, verb)
                raise doc.error(loc, str(exc), ".".join(str(p) for p in loc)) from None
    return out


class ActionRunner:
    """Carries out the due actions before each scan: HMI writes, and the bench's scripted faults.

    `thermocouples` is where a faked reading goes (channel 0-3 -> raw SM 1231
    value, the I/O driver applies it); `line` is the cable to an emulated drive
    (`job.serial_line.SerialLine`), None with a real drive. An action the
    bench cannot carry out is refused here, before the run starts.
    """

    def __init__(self, cpu, actions: list[Action], thermocouples: dict[int, int] | None = None,
                 line=None, press_ms: int = PRESS_MS, on_fire: Callable[[str], None] | None = None) -> None:
        self.cpu, self.thermocouples, self.line, self.on_fire = cpu, thermocouples, line, on_fire
        checked = [self._check(a) for a in actions]
        self.pending = sorted(checked, key=lambda a: (a.at_ns is None, a.at_ns or 0, a.at_count or 0))
        self.followups: list[tuple[int, int, Action]] = []
        self.press_ns = press_ms * 1_000_000
        self.log: list[dict] = []
        self._seq = 0

    def _check(self, a: Action) -> Action:
        """`a` with its value as the tag stores it; ActionError if this bench cannot carry it out."""
        if self.line is None and (a.verb in (*_FIXED_TARGET, "drive") or a.target in _FIXED_TARGET.values()):
            raise ActionError(f"action '{a}': needs the emulated drive; with a real drive on --port "
                              "cut the cable, silence or stop the drive by hand")
        if self.thermocouples is None and a.target in THERMOCOUPLES:
            raise ActionError(f"action '{a}': this bench has no thermocouple inputs to fake")
        if a.verb not in ("press", "set"):
            return a
        target = button(a.target, self.cpu.tags) if a.verb == "press" else a.target  # parsed without the table
        try:
            value = _check_tag(a.verb, target, a.value, self.cpu.tags)
        except ValueError as exc:
            raise ActionError(f"action '{a}': {exc}") from None
        return Action(a.verb, target, value, a.at_ns, a.at_count, a.for_ns)

    def before_scan(self, since_start_ns: int, count: int) -> None:
        """Apply what is due at `since_start_ns` (time since start-up) and HSC count `count`."""
        while self.followups and self.followups[0][0] <= since_start_ns:
            _, _, a = heapq.heappop(self.followups)
            self._apply(a, since_start_ns, announce=a.verb == "restore")
        for a in [a for a in self.pending if a.due(since_start_ns, count)]:
            self.pending.remove(a)
            self._apply(a, since_start_ns, announce=True)
            if a.verb == "press":
                self._later(since_start_ns + self.press_ns, Action("set", a.target, False))
            elif a.for_ns:
                self._later(since_start_ns + a.for_ns, Action("restore", a.target))

    def _later(self, due_ns: int, action: Action) -> None:
        self._seq += 1
        heapq.heappush(self.followups, (due_ns, self._seq, action))

    def _apply(self, a: Action, since_start_ns: int, announce: bool) -> None:
        if a.verb in ("press", "set"):
            self.cpu.queue_write(a.target, a.value)
        elif a.target in THERMOCOUPLES:
            channel = THERMOCOUPLES.index(a.target)
            if a.verb == "restore":
                self.thermocouples.pop(channel, None)
            else:
                self.thermocouples[channel] = WIRE_BREAK if a.verb == "break" else round(a.value * 10)
        else:
            self.line.apply(a.verb, a.target)
        if announce:
            self.log.append({"t_s": since_start_ns / 1e9, "action": str(a)})
            if self.on_fire is not None:
                self.on_fire(str(a))

    @property
    def done(self) -> bool:
        return not self.pending and not self.followups
