"""The check of unused channels, for suspension runs and dynos alike.

Every numeric column a model does not use (a temperature, a coil voltage, an actuator
load) is checked against the residual of the best model: its correlation with that
residual, its correlation with the measured channel itself (a channel that follows the
measurement may be its consequence, not its cause), and the held-out gain of using it
as an input. How it is used as an input is the pipeline's stage (`gain_of`): a force
between the masses of a run, c, c·sign(v), c·v terms on a dyno.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

SAME_AS_MEASURED = 0.995
"""A column this correlated with a measured channel is that measurement (a raw copy), not an input."""
CAUSE_OR_CONSEQUENCE = 0.5
"""A channel correlated this strongly with the measured channel may be a consequence of it."""


@dataclass
class ChannelScore:
    corr_with_residual: float
    """correlation with the best model's residual (runs: held-out samples; dynos: all samples)"""
    corr_with_measured: float
    """correlation with the measured channel itself (`ChannelCheck.measured`), on the same samples"""
    heldout_gain: float
    """held-out gain of the best model with the channel as an input"""
    terms: list[str]
    """the channel's terms in that model"""


@dataclass
class ChannelCheck:
    measured: str
    """the measured channel the correlations refer to (runs: travel or the first channel; dynos: force)"""
    checked: dict[str, ChannelScore] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)
    """columns not checked, with the reason"""
    strongest: str | None = None
    strongest_gain: float = 0.0
    note: str | None = None
    """what a channel that helps does and does not show (when any was checked)"""


def usable(columns: list[dict[str, np.ndarray]], measured: list[dict[str, np.ndarray]]) -> tuple[list[str], dict[str, str]]:
    """Columns every file has that are worth checking, and those left out with the reason.

    `columns` and `measured` hold, per file, the unused columns and the measured channels; the
    columns are checked in the first file's order.
    """
    common = [c for c in columns[0] if all(c in cols for cols in columns[1:])] if columns else []
    keep, skipped = [], {}
    for c in common:
        if any(np.ptp(cols[c]) == 0.0 for cols in columns):
            skipped[c] = "constant"
            continue
        r, name = max((abs(float(np.corrcoef(cols[c], m)[0, 1])), k)
                      for cols, meas in zip(columns, measured) for k, m in meas.items())
        if r > SAME_AS_MEASURED:
            skipped[c] = f"a copy of the measured {name} (|r| = {r:.3f})"
            continue
        keep.append(c)
    return keep, skipped


def _corr(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.corrcoef(a, b)[0, 1]) if np.std(a) > 0 and np.std(b) > 0 else 0.0


def check(keep: list[str], skipped: dict[str, str], column: Callable[[str], np.ndarray], residual: np.ndarray,
          measured: str, measured_values: np.ndarray, gain_of: Callable[[str], tuple[float, list[str]]],
          consequence: str) -> ChannelCheck:
    """Score every kept channel: `column(c)` its samples (those of `residual` and `measured_values`),
    `gain_of(c)` its held-out gain as an input and the terms used; `consequence` examples of
    channels that follow the measurement, for the note."""
    out = ChannelCheck(measured, skipped=skipped)
    for c in keep:
        col = column(c)
        gain, terms = gain_of(c)
        out.checked[c] = ChannelScore(_corr(residual, col), _corr(measured_values, col), gain, terms)
    if out.checked:
        c = max(out.checked, key=lambda k: out.checked[k].heldout_gain)
        out.strongest, out.strongest_gain = c, out.checked[c].heldout_gain
        r = out.checked[c].corr_with_measured
        out.note = (f"a channel is checked as a possible input; one that follows the measured {measured} may instead "
                    f"be its consequence ({consequence}), and a model using it cannot predict the {measured} without "
                    "that sensor" + (f": {c} correlates with the {measured} itself at r = {r:+.2f}"
                                     if abs(r) > CAUSE_OR_CONSEQUENCE else ""))
    return out
