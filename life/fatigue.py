"""Rainflow cycles of long force histories and Miner's damage sum.

Counting is ASTM E1049-85 §5.4.4 as the `rainflow` library implements it; this
module only keeps histories short. A force history is a list of pieces, each the
turning points of a stretch of signal and how many times in a row it repeats. A
piece B repeated N times contributes its first copy to the counted sequence and,
for the other N − 1 copies, the cycles of B closed on itself (rotated to start and
end at its maximum): the cycles a periodic signal adds with each further period.
tests/life/test_life_fatigue.py checks this against counting the expanded history.

Damage by Miner's rule on a Basquin S–N line: D = Σ nᵢ / N(Sᵢ), with
N(S) = N_ref·(S_ref / S)^m for a force range S [N].
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import rainflow

from life.settings import SNCurve


def turning_points(x: np.ndarray) -> np.ndarray:
    """The signal reduced to its first point, its reversals and its last point (plateaus merged).

    Counting these gives the same cycles as counting the signal itself, at a
    fraction of the length.
    """
    x = np.asarray(x, dtype=float)
    if x.size < 3:
        return x.copy()
    y = x[np.concatenate(([True], np.diff(x) != 0.0))]
    if y.size < 3:
        return y
    d = np.diff(y)
    s = np.sign(d)
    inner = np.flatnonzero(s[:-1] != s[1:]) + 1  # plateaus are merged, so no sign is 0
    return np.concatenate((y[:1], y[inner], y[-1:]))


@dataclass
class Piece:
    points: np.ndarray
    repeat: int = 1


@dataclass
class LoadHistory:
    """A force history [N] as pieces of turning points, a piece standing for `repeat` copies in a row."""

    pieces: list[Piece] = field(default_factory=list)

    def add(self, points: np.ndarray, repeat: int = 1) -> None:
        if points.size and repeat > 0:
            self.pieces.append(Piece(points, int(repeat)))

    def extend(self, other: "LoadHistory") -> None:
        self.pieces.extend(other.pieces)

    def expanded(self) -> np.ndarray:
        """The history written out in full (for tests and small histories)."""
        parts = [np.tile(p.points, p.repeat) for p in self.pieces]
        return np.concatenate(parts) if parts else np.empty(0)


def _count(seq: np.ndarray) -> tuple[list[float], list[float]]:
    ranges, counts = [], []
    for rng, _mean, count, _i, _j in rainflow.extract_cycles(seq.tolist()):
        if rng == 0.0:  # a flat signal's "cycle": no load, no count
            continue
        ranges.append(rng)
        counts.append(count)
    return ranges, counts


def _from_to(seq: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    frm, to, counts = [], [], []
    for rng, _mean, count, i, j in rainflow.extract_cycles(seq.tolist()):
        if rng == 0.0:
            continue
        frm.append(seq[i])
        to.append(seq[j])
        counts.append(count)
    return np.asarray(frm, dtype=float), np.asarray(to, dtype=float), np.asarray(counts, dtype=float)


def cycles_from_to(history: LoadHistory) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rainflow cycles of the whole history as (from, to, count): the same cycles as `cycles`,
    with where each starts and ends (for from–to and range–mean matrices)."""
    if not history.pieces:
        return np.empty(0), np.empty(0), np.empty(0)
    parts = [_from_to(np.concatenate([p.points for p in history.pieces]))]
    for p in history.pieces:
        if p.repeat > 1:
            k = int(np.argmax(p.points))
            f, t, c = _from_to(np.concatenate((p.points[k:], p.points[:k], p.points[k:k + 1])))
            parts.append((f, t, c * (p.repeat - 1)))
    return tuple(np.concatenate([q[i] for q in parts]) for i in range(3))


def closed_cycles(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cycles one more period of a repeating block adds: the block closed on itself, from its maximum."""
    k = int(np.argmax(points))
    loop = np.concatenate((points[k:], points[:k], points[k:k + 1]))
    r, c = _count(loop)
    return np.asarray(r), np.asarray(c)


def cycles(history: LoadHistory) -> tuple[np.ndarray, np.ndarray]:
    """Rainflow ranges [N] and counts (1 for a full cycle, 0.5 for a half) of the whole history."""
    if not history.pieces:
        return np.empty(0), np.empty(0)
    ranges, counts = _count(np.concatenate([p.points for p in history.pieces]))
    r_all, c_all = [np.asarray(ranges)], [np.asarray(counts)]
    for p in history.pieces:
        if p.repeat > 1:
            r, c = closed_cycles(p.points)
            r_all.append(r)
            c_all.append(c * (p.repeat - 1))
    return np.concatenate(r_all), np.concatenate(c_all)


def miner_damage(ranges: np.ndarray, counts: np.ndarray, sn: SNCurve) -> float:
    """Miner's sum D = Σ nᵢ·(Sᵢ/S_ref)^m / N_ref [-] (1 = the reference life is used up)."""
    if ranges.size == 0:
        return 0.0
    return float(np.sum(counts * (ranges / sn.ref_range_N) ** sn.slope) / sn.ref_cycles)


def equivalent_range(ranges: np.ndarray, counts: np.ndarray, slope: float) -> float:
    """The constant range [N] that does the same damage in the same number of cycles."""
    n = float(counts.sum())
    if n == 0.0:
        return 0.0
    return float((np.sum(counts * ranges ** slope) / n) ** (1.0 / slope))


def range_histogram(ranges: np.ndarray, counts: np.ndarray, bins: int) -> dict:
    """Cycle counts per range bin, from 0 to the largest range [N]."""
    top = float(ranges.max()) if ranges.size else 1.0
    n, edges = np.histogram(ranges, bins=bins, range=(0.0, top or 1.0), weights=counts)
    return {"edges_N": edges.tolist(), "cycles": n.tolist()}


def fatigue_summary(history: LoadHistory, sn: SNCurve, bins: int) -> dict:
    """Damage, cycle count, largest and equivalent range, and the range histogram of one force."""
    r, c = cycles(history)
    return {"damage": miner_damage(r, c, sn), "cycles": float(c.sum()),
            "max_range_N": float(r.max()) if r.size else 0.0,
            "equivalent_range_N": equivalent_range(r, c, sn.slope),
            "range_histogram": range_histogram(r, c, bins)}
