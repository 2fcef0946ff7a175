"""The HMI's own settings beside the tag table: alarms, trends, push buttons, limit pairs.

Kept in `hmi/hmi.yaml` (or a file given with `--hmi-config`) and checked against the
tag table at start, so a renamed tag is an error at start, not a dead alarm.
"""
from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

from hmi.conditions import Condition
from hmi.run_state import DERIVED

from plc.yamlfile import YamlDoc

DEFAULT_PATH = Path(__file__).with_name("hmi.yaml")


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True)


def _condition(v: str) -> str:
    Condition.parse(v)
    return v


class AlarmDef(_Model):
    """An alarm is active while its condition holds, e.g. ``Comm_Fault == true``."""

    id: str = Field(pattern=r"^[a-z][a-z0-9_]*$")
    when: str
    alarm_class: Literal["fault", "warning", "info"] = Field(alias="class")
    """Faults (red) and warnings (yellow) wait for an acknowledgement; information does not."""
    text: str = Field(description="the text on the bench (Swedish)")
    text_en: str
    screen: Literal["overview", "root", "program", "temperature", "cooling", "velocity", "trend"] = Field(
        "root", description="the screen that shows what raised it: the alarm's jump goes there")
    detail: str | None = Field(None, description="a value (tag or derived) kept with the alarm when it comes, "
                                                 "e.g. Temp_Trip: which thermometer, its reading and limit")

    _when = field_validator("when")(_condition)

    @property
    def condition(self) -> Condition:
        return Condition.parse(self.when)

    @property
    def tag(self) -> str:
        return self.condition.tag

    @property
    def needs_ack(self) -> bool:
        return self.alarm_class != "info"


class TrendDef(_Model):
    speed: str = Field(description="drum tangential speed tag [km/h]")
    temperatures: list[str] = Field(min_length=1, max_length=8)
    window_s: int = Field(600, ge=10, le=24 * 3600)
    scales: dict[str, tuple[float, float]] = Field(default_factory=dict,
                                                   description="fixed axis range per unit, until the user zooms")


class LimitPair(_Model):
    """Two limits that must stay ordered: lower < upper."""

    lower: str
    upper: str


class Explanation(_Model):
    when: str
    text: str
    text_en: str

    _when = field_validator("when")(_condition)


class PressCheck(_Model):
    """What a press should lead to, so the panel can say whether the PLC took it.

    After the press the server watches up to `within_s`: `refused` holding means the
    PLC refused; every condition of `done` holding means it took the press. The first
    `because` that holds says why a press was refused or had no effect.
    """

    done: list[str] = Field(min_length=1)
    refused: str | None = None
    within_s: float = Field(1.5, gt=0, le=10)
    because: list[Explanation] = Field(default_factory=list)

    @field_validator("done")
    @classmethod
    def _done(cls, v: list[str]) -> list[str]:
        return [_condition(c) for c in v]

    _refused = field_validator("refused")(lambda v: None if v is None else _condition(v))


class HmiConfig(_Model):
    alarms: list[AlarmDef]
    trends: TrendDef
    buttons: list[str] = Field(default_factory=list,
                               description="Bool tags that act as push buttons (set while pressed), not switches")
    limit_pairs: list[LimitPair] = Field(default_factory=list)
    press_checks: dict[str, PressCheck] = Field(default_factory=dict)


def load_hmi_config(path: str | Path, tag_names: set[str]) -> HmiConfig:
    """Load and check that every tag it names exists in the tag table."""
    doc = YamlDoc.load(path)
    cfg = doc.validate(HmiConfig, doc.data if doc.data is not None else {})
    named = [(("alarms", i, "when"), a.tag) for i, a in enumerate(cfg.alarms)]
    named += [(("trends", "speed"), cfg.trends.speed)]
    named += [(("trends", "temperatures", i), t) for i, t in enumerate(cfg.trends.temperatures)]
    named += [(("buttons", i), b) for i, b in enumerate(cfg.buttons)]
    named += [(("limit_pairs", i, side), getattr(p, side)) for i, p in enumerate(cfg.limit_pairs)
              for side in ("lower", "upper")]
    for button, check in cfg.press_checks.items():
        named += [(("press_checks", button), button)]
        named += [(("press_checks", button, "done", i), Condition.parse(c).tag) for i, c in enumerate(check.done)]
        if check.refused:
            named += [(("press_checks", button, "refused"), Condition.parse(check.refused).tag)]
        named += [(("press_checks", button, "because", i), Condition.parse(b.when).tag)
                  for i, b in enumerate(check.because)]
    named += [(("alarms", i, "detail"), a.detail) for i, a in enumerate(cfg.alarms) if a.detail]
    known = set(tag_names) | set(DERIVED)      # the run state is pushed like a tag
    for loc, tag in named:
        if tag not in known:
            raise doc.error(loc, f"tag {tag!r} is not in the tag table", ".".join(map(str, loc)))
    return cfg
