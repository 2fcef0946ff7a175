"""The panel's program library: the shipped test programs and the lab's own, versioned on disk.

The thesis's panel leads from "Program" to the customer programs, one button each
(§3.6); here a program is chosen the same way and downloaded into the PLC's step
table like a WinCC recipe. An engineer edits, copies and saves programs; each save
is checked field by field against the step table's limits first, then kept as a new
version (who, when) in one YAML file per version under the HMI's state folder, so the
library, and every earlier version, survive a restart.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from networks.program_file import MAX_STEPS, PRESET_SPEEDS_KMH, TestProgram, load_program, shipped_programs
from plc.yamlfile import YamlDoc

MAX_NAME = 60
MAX_DESCRIPTION = 200
MAX_ROTATIONS = 10_000_000
MAX_CYCLES = 100_000
MAX_COUNT_LIMIT = 100_000_000
"""The step table's and Count_Limit's limits (networks/hmi_tags.yaml, `networks.program_file`)."""


class ProgramRefused(ValueError):
    """A program that may not be saved: one `{field, sv, en}` per field at fault."""

    def __init__(self, errors: list[dict]):
        super().__init__("; ".join(f"{e['field']}: {e['en']}" for e in errors))
        self.errors = errors


class ProgramVersion(BaseModel):
    """One saved version as it is kept on disk."""

    model_config = ConfigDict(extra="forbid")
    version: int = Field(ge=1)
    saved_by: str = Field(min_length=1, max_length=64)
    saved_ns: int = Field(ge=0)
    program: TestProgram


@dataclass(frozen=True)
class Entry:
    id: str
    """`shipped:<name>` or `lab:<slug>`."""
    program: TestProgram
    version: int | None = None
    saved_by: str | None = None
    saved_ns: int | None = None

    def as_dict(self) -> dict:
        p = self.program
        return {"id": self.id, "source": self.id.split(":", 1)[0], "version": self.version,
                "saved_by": self.saved_by, "saved_ns": self.saved_ns,
                "program": {"name": p.name, "description": p.description, "cycles": p.cycles,
                            "count_limit": p.count_limit,
                            "steps": [{"speed_kmh": s.speed_kmh, "rotations": s.rotations} for s in p.steps]}}


def _whole(v: Any, lo: int, hi: int) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and lo <= v <= hi


def check_program(data: Any) -> TestProgram:
    """`data` (a program as the editor sends it) as a `TestProgram`, or ProgramRefused naming each bad field."""
    if not isinstance(data, dict):
        raise ProgramRefused([{"field": "program", "sv": "ett program väntades", "en": "expected a program"}])
    errors: list[dict] = []

    def bad(field: str, sv: str, en: str) -> None:
        errors.append({"field": field, "sv": sv, "en": en})

    name = data.get("name")
    if not isinstance(name, str) or not name.strip():
        bad("name", "Namn: skriv ett namn", "Name: type a name")
    elif len(name.strip()) > MAX_NAME:
        bad("name", f"Namn: högst {MAX_NAME} tecken", f"Name: at most {MAX_NAME} characters")
    description = data.get("description", "")
    if not isinstance(description, str) or len(description) > MAX_DESCRIPTION:
        bad("description", f"Beskrivning: högst {MAX_DESCRIPTION} tecken", f"Description: at most {MAX_DESCRIPTION} characters")
    steps = data.get("steps")
    if not isinstance(steps, list) or not 1 <= len(steps) <= MAX_STEPS:
        bad("steps", f"Steg: 1 till {MAX_STEPS} steg", f"Steps: 1 to {MAX_STEPS} steps")
        steps = []
    speeds = ", ".join(f"{s:g}" for s in PRESET_SPEEDS_KMH)
    for i, step in enumerate(steps, start=1):
        step = step if isinstance(step, dict) else {}
        speed = step.get("speed_kmh")
        if isinstance(speed, bool) or not isinstance(speed, (int, float)) or float(speed) not in PRESET_SPEEDS_KMH:
            bad(f"steps.{i}.speed_kmh", f"Steg {i}, hastighet: en av förvalen {speeds} km/h",
                f"Step {i}, speed: one of the presets {speeds} km/h")
        if not _whole(step.get("rotations"), 1, MAX_ROTATIONS):
            bad(f"steps.{i}.rotations", f"Steg {i}, varv: ett heltal 1 … {MAX_ROTATIONS:_}".replace("_", " "),
                f"Step {i}, rotations: a whole number 1 … {MAX_ROTATIONS:,}")
    cycles = data.get("cycles", 1)
    if not _whole(cycles, 1, MAX_CYCLES):
        bad("cycles", f"Varv i listan: ett heltal 1 … {MAX_CYCLES:_}".replace("_", " "),
            f"Passes: a whole number 1 … {MAX_CYCLES:,}")
    limit = data.get("count_limit")
    if limit is not None and not _whole(limit, 1, MAX_COUNT_LIMIT):
        bad("count_limit", f"Varvgräns: ett heltal 1 … {MAX_COUNT_LIMIT:_}, eller tom för summan".replace("_", " "),
            f"Count limit: a whole number 1 … {MAX_COUNT_LIMIT:,}, or empty for the total")
    unknown = set(data) - {"name", "description", "steps", "cycles", "count_limit"}
    if unknown:
        bad(sorted(unknown)[0], f"okänt fält {sorted(unknown)[0]!r}", f"unknown field {sorted(unknown)[0]!r}")
    if errors:
        raise ProgramRefused(errors)
    try:   # the file format's own model has the last word
        program = TestProgram.model_validate({**data, "name": name.strip()})
    except ValidationError as exc:
        e = exc.errors()[0]
        field = ".".join(map(str, e["loc"]))
        raise ProgramRefused([{"field": field, "sv": f"{field}: {e['msg']}", "en": f"{field}: {e['msg']}"}]) from None
    if program.count_limit > MAX_COUNT_LIMIT:
        raise ProgramRefused([{"field": "count_limit", "sv": f"Varvgräns: summan av varven är över {MAX_COUNT_LIMIT:_}"
                               .replace("_", " "), "en": f"Count limit: the total is above {MAX_COUNT_LIMIT:,}"}])
    return program


def _slug(name: str) -> str:
    s = re.sub(r"[^a-z0-9]+", "-", name.lower().translate(str.maketrans("åäöéü", "aaoeu"))).strip("-")
    return s[:40] or "program"


class ProgramLibrary:
    """The shipped programs (read-only) and the lab's, under `folder/<slug>/v0001.yaml`, `v0002.yaml`, ..."""

    def __init__(self, folder: str | Path, wall_clock: Callable[[], int]):
        self.folder, self._clock = Path(folder), wall_clock
        self._shipped = {f"shipped:{n}": Entry(f"shipped:{n}", load_program(n)) for n in shipped_programs()}

    def _versions(self, slug: str) -> list[Path]:
        return sorted((self.folder / slug).glob("v*.yaml"))

    def _read(self, path: Path) -> Entry:
        doc = YamlDoc.load(path)
        v = doc.validate(ProgramVersion, doc.data)
        return Entry(f"lab:{path.parent.name}", v.program, v.version, v.saved_by, v.saved_ns)

    def entries(self) -> list[Entry]:
        """Every program, shipped first, each lab program at its newest version."""
        lab = [self._read(self._versions(d.name)[-1]) for d in sorted(self.folder.glob("*"))
               if d.is_dir() and self._versions(d.name)]
        return [*self._shipped.values(), *lab]

    def get(self, program_id: str) -> Entry:
        if program_id in self._shipped:
            return self._shipped[program_id]
        kind, _, slug = program_id.partition(":")
        versions = self._versions(slug) if kind == "lab" and re.fullmatch(r"[a-z0-9-]{1,40}", slug) else []
        if not versions:
            raise KeyError(f"no program {program_id!r} in the library")
        return self._read(versions[-1])

    def history(self, program_id: str) -> list[Entry]:
        kind, _, slug = program_id.partition(":")
        if kind != "lab" or not re.fullmatch(r"[a-z0-9-]{1,40}", slug):
            return [self.get(program_id)]
        return [self._read(p) for p in self._versions(slug)]

    def save(self, data: Any, user: str, program_id: str | None = None) -> Entry:
        """A new version of lab program `program_id`, or a new lab program (a copy) if None.

        Shipped programs are never overwritten: saving one makes a lab copy. Raises ProgramRefused."""
        program = check_program(data)
        own = program_id if program_id is not None and program_id.startswith("lab:") else None
        if own is not None:
            self.get(own)               # it must exist
        if program.name.casefold() in {e.program.name.casefold() for e in self.entries() if e.id != own}:
            raise ProgramRefused([{"field": "name", "sv": f"Namn: det finns redan ett program som heter {program.name!r}",
                                   "en": f"Name: there is already a program called {program.name!r}"}])
        if own is not None:
            slug = own[4:]
        else:
            slug, n = _slug(program.name), 2
            while (self.folder / slug).exists():
                slug, n = f"{_slug(program.name)[:36]}-{n}", n + 1
        versions = self._versions(slug)
        number = int(versions[-1].stem[1:]) + 1 if versions else 1
        record = ProgramVersion(version=number, saved_by=user, saved_ns=self._clock(), program=program)
        path = self.folder / slug / f"v{number:04d}.yaml"
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(_yaml(record), encoding="utf-8")
        tmp.replace(path)       # a crash leaves the old version newest, never half a file
        return self._read(path)


def _yaml(record: ProgramVersion) -> str:
    data = record.model_dump(mode="json")
    return ("# camdrum HMI program library: one file per saved version\n"
            + yaml.safe_dump(data, sort_keys=False, allow_unicode=True))

