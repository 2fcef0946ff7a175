"""What the panel page needs besides live values: the tags it shows, texts, the program, constants.

The screens themselves are laid out by hand in `static/hmi.html`; this is the data
behind them. Tags carry their type, unit and limits so the page can check an entry
before sending it (the server checks again); the loaded test program gives its name,
description and steps for the program screen.
"""
from __future__ import annotations

from typing import Any, Sequence

from rig.constants import KMH_PER_DRUM_HZ, SUPPLY_HZ_PER_DRUM_HZ
from hmi.entry import tag_type, writable
from hmi.hmi_config import HmiConfig
from hmi.texts import Texts
from networks.program_file import PRESET_SPEEDS_KMH


def program_info(program) -> dict | None:
    """A `networks.program_file.TestProgram` as the program screen shows it."""
    if program is None:
        return None
    return {"name": program.name, "description": program.description, "cycles": program.cycles,
            "count_limit": program.count_limit,
            "steps": [{"speed_kmh": s.speed_kmh, "rotations": s.rotations} for s in program.steps]}


def panel(tags: Sequence[Any], config: HmiConfig, texts: Texts, program: dict | None, can_write: bool,
          push_period_s: float) -> dict:
    units = {t.name: t.unit or "" for t in tags}
    trend_tags = [config.trends.speed, *config.trends.temperatures]
    return {
        "tags": {t.name: {"type": tag_type(t), "unit": t.unit or "", "min": t.min, "max": t.max,
                          "writable": writable(t), "button": t.name in config.buttons} for t in tags},
        "texts": texts.for_page(),
        "program": program,
        "can_write": can_write,
        "limit_pairs": [p.model_dump() for p in config.limit_pairs],
        "alarm_screens": {a.id: a.screen for a in config.alarms},
        "preset_speeds_kmh": list(PRESET_SPEEDS_KMH),
        "constants": {"kmh_per_drum_hz": KMH_PER_DRUM_HZ, "supply_hz_per_drum_hz": SUPPLY_HZ_PER_DRUM_HZ},
        "trends": {"speed": config.trends.speed, "temperatures": config.trends.temperatures,
                   "units": {k: units.get(k, "") for k in trend_tags},
                   "scales": {u: list(r) for u, r in config.trends.scales.items()},
                   "window_samples": int(config.trends.window_s / push_period_s)},
    }
