"""The HMI's own settings beside the tag table: which tags are alarms, trends and push buttons.

Kept in `hmi/hmi.yaml` (or a file given with `--hmi-config`) and checked against the
tag table at start, so a renamed tag is an error at start, not a dead alarm.
"""
from __future__ import annotations

from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, field_validator

from hmi.conditions import Condition

from plc.yamlfile import YamlDoc

DEFAULT_PATH = Path(__file__).with_name("hmi.yaml")


class AlarmDef(BaseModel):
    """An alarm is active while its condition holds, e.g. ``Comm_Fault == true``."""

    model_config = ConfigDict(extra="forbid")
    id: str = Field(pattern=r"^[a-z][a-z0-9_]*$")
    when: str
    text: str

    @field_validator("when")
    @classmethod
    def _condition(cls, v: str) -> str:
        Condition.parse(v)
        return v

    @property
    def condition(self) -> Condition:
        return Condition.parse(self.when)

    @property
    def tag(self) -> str:
        return self.condition.tag


class TrendDef(BaseModel):
    model_config = ConfigDict(extra="forbid")
    speed: str = Field(description="drum tangential speed tag [km/h]")
    temperatures: list[str] = Field(min_length=1, max_length=8)
    window_s: int = Field(600, ge=10, le=24 * 3600)


class HmiConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")
    alarms: list[AlarmDef]
    trends: TrendDef
    buttons: list[str] = Field(default_factory=list,
                               description="Bool tags that act as push buttons (set while pressed), not switches")


def load_hmi_config(path: str | Path, tag_names: set[str]) -> HmiConfig:
    """Load and check that every tag it names exists in the tag table."""
    doc = YamlDoc.load(path)
    cfg = doc.validate(HmiConfig, doc.data if doc.data is not None else {})
    named = [(("alarms", i, "when"), a.tag) for i, a in enumerate(cfg.alarms)]
    named += [(("trends", "speed"), cfg.trends.speed)]
    named += [(("trends", "temperatures", i), t) for i, t in enumerate(cfg.trends.temperatures)]
    named += [(("buttons", i), b) for i, b in enumerate(cfg.buttons)]
    for loc, tag in named:
        if tag not in tag_names:
            raise doc.error(loc, f"tag {tag!r} is not in the tag table", ".".join(map(str, loc)))
    return cfg
