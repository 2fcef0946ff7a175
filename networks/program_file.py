"""Test programs as the technician writes them: YAML, validated at the edge.

A test program is a list of steps, each a speed (one of the drive's seven
presets, km/h) and a number of drum rotations, optionally repeated. The count
limit of the program is the total of its rotations unless given.

```yaml
name: Front fork, customer A
steps:
  - {speed_kmh: 18, rotations: 5000}
cycles: 1            # repeat the list this many times
count_limit: 5000    # optional; default = cycles * sum of rotations
```
"""
from __future__ import annotations

from importlib import resources
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from rig.constants import KMH_PER_DRUM_HZ, SUPPLY_HZ_PER_DRUM_HZ
from plc.errors import ConfigError
from plc.yamlfile import YamlDoc

PRESET_SPEEDS_KMH = (12.0, 18.0, 20.0, 25.0, 35.0, 40.0, 45.0)
"""The seven program speeds; the drive stores one preset frequency for each (thesis §3.6)."""

MAX_STEPS = 16
"""Steps the PLC's step table (DB "Steps") holds."""


def supply_hz_for(speed_kmh: float) -> float:
    """Drive frequency [Hz] for a tangential drum speed [km/h]: v / 12 km/h * 16.1 Hz (eq. 1.26-1.27)."""
    return speed_kmh / KMH_PER_DRUM_HZ * SUPPLY_HZ_PER_DRUM_HZ


def preset_number(speed_kmh: float) -> int:
    """1-based preset index of a program speed."""
    return PRESET_SPEEDS_KMH.index(float(speed_kmh)) + 1


class Step(BaseModel):
    model_config = ConfigDict(extra="forbid")

    speed_kmh: float
    rotations: int = Field(gt=0, le=10_000_000)

    @field_validator("speed_kmh")
    @classmethod
    def _is_preset(cls, v: float) -> float:
        if float(v) not in PRESET_SPEEDS_KMH:
            raise ValueError(f"must be one of the seven preset speeds {list(PRESET_SPEEDS_KMH)} km/h")
        return float(v)


class TestProgram(BaseModel):
    model_config = ConfigDict(extra="forbid")
    __test__ = False  # not a pytest class

    name: str
    description: str = ""
    steps: list[Step] = Field(min_length=1, max_length=MAX_STEPS)
    cycles: int = Field(default=1, ge=1, le=100_000)
    count_limit: int | None = Field(default=None, gt=0, le=100_000_000)

    @model_validator(mode="after")
    def _limit(self) -> "TestProgram":
        if self.count_limit is None:
            self.count_limit = self.cycles * sum(s.rotations for s in self.steps)
        return self

    @property
    def total_rotations(self) -> int:
        return self.cycles * sum(s.rotations for s in self.steps)


def step_table(program: TestProgram) -> dict[str, int]:
    """The program as the PLC holds it: DB2's step table (preset number, rotations; unused steps 0),
    the steps in it, the passes and the count limit (the tags `LoadTestProgram` and an HMI download write)."""
    steps = program.steps
    table: dict[str, int] = {}
    for i in range(MAX_STEPS):
        table[f"Step{i + 1}_Preset"] = preset_number(steps[i].speed_kmh) if i < len(steps) else 0
        table[f"Step{i + 1}_Rotations"] = steps[i].rotations if i < len(steps) else 0
    return table | {"Steps_In_Program": len(steps), "Cycles_In_Program": program.cycles,
                    "Count_Limit": program.count_limit}


class ProgramFileError(ConfigError):
    """A test program file that does not validate: names the file, line and field."""

    field_format = " field {}:"


def parse_program(text: str, source: str = "<string>") -> TestProgram:
    doc = YamlDoc(text, source, ProgramFileError)
    return doc.validate(TestProgram, doc.data)


def load_program(name_or_path: str | Path) -> TestProgram:
    """A program by file path, or by the name of one shipped in networks/programs (e.g. "demo")."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") and path.exists():
        return parse_program(path.read_text(), str(path))
    shipped = resources.files("networks") / "programs" / f"{name_or_path}.yaml"
    if shipped.is_file():
        return parse_program(shipped.read_text(), f"networks/programs/{name_or_path}.yaml")
    raise ProgramFileError("no such program file, and no shipped program of that name "
                           f"(shipped: {', '.join(shipped_programs())})", str(name_or_path))


def shipped_programs() -> list[str]:
    folder = resources.files("networks") / "programs"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml"))
