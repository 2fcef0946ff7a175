"""The verdict, its thresholds and the minimum gain: one set of rules for suspension runs and dynos.

A model's held-out error is compared with the noise level of the measurement it predicts
(scaled units for runs, newtons for dynos): its structure is the RMS beyond that noise
(`metrics.structure`). The baseline fits to noise level (`none`), or the best finding
leaves noise (`explained`), or something is left (`unexplained`).
"""
from __future__ import annotations

from enum import StrEnum

from .metrics import structure

NONE_RATIO = 0.5
"""A residual whose non-noise part is below this fraction of the noise std fits to noise level."""
EXPLAINED_LEFT = 0.7
"""A finding explains the discrepancy when the held-out structure it leaves is at most this
fraction of the noise std (true hidden effects leave 0–0.5 by the estimator's scatter; a
drum runout half-fitted by a wrong pair left 1.0)."""
MIN_GAIN = 0.10
"""A candidate, a data-driven term set or a channel must cut the held-out RMSE it is compared
with by at least this much to count; the sparse regression proposes only term sets that do."""
SECOND_Z = 4.0
"""A second (third) library effect of a run counts when its held-out change is this many noise
standard errors (`discover.heldout_z`): about one chance in 30,000 that noise alone did it. (A
dyno ranks its pairs by the information criterion alone.)"""
SECOND_SHARE = 0.5
"""... and it removes at least this share of what the model it joins leaves beyond noise (held-out
mean-square excess over the noise variance): beyond noise is not enough, since a model of the wrong
form leaves real, repeatable structure that any extra parameter takes a part of. Set on null and
single-effect cases only and then frozen (docs/discovery.md, "How the thresholds were set")."""
SECOND_MSE = 0.02
"""... and it removes at least this much mean-square residual, as a fraction of the noise variance
(a component of 0.14 σ RMS): smaller gains are real but not worth a parameter."""


class Verdict(StrEnum):
    NONE = "none"
    EXPLAINED = "explained"
    UNEXPLAINED = "unexplained"


def gain(after: float, before: float) -> float:
    """Held-out gain: the fraction of the RMSE `before` that `after` removes."""
    return 1.0 - after / before


def cuts(after: float, before: float) -> bool:
    """Does an RMSE of `after` cut `before` by the minimum gain?"""
    return after < (1.0 - MIN_GAIN) * before


def fits_noise(rmse: float, noise: float) -> bool:
    """The residual is noise: nothing to explain."""
    return structure(rmse, noise) <= NONE_RATIO * noise


def leaves_noise(rmse: float, noise: float) -> bool:
    """What a finding leaves is noise: it explains the discrepancy."""
    return structure(rmse, noise) <= EXPLAINED_LEFT * noise


def decide(baseline_rmse: float, best_rmse: float | None, noise: float) -> Verdict:
    """The verdict from the baseline's held-out RMSE and the best finding's (None: no finding)."""
    if fits_noise(baseline_rmse, noise):
        return Verdict.NONE
    if best_rmse is not None and leaves_noise(best_rmse, noise):
        return Verdict.EXPLAINED
    return Verdict.UNEXPLAINED
