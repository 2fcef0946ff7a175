"""What a stretch of the test did to the suspension, added up segment by segment.

A `Summary` reduces one simulated segment (a revolution, a ramp chunk) to what
the report needs: time histograms of travel and travel velocity, the turning
points of the spring and damper forces (for rainflow), peaks, bottoming and
lift-off events, and the energies. A `Tally` adds summaries, each possibly
repeated: a converged revolution standing for the rest of its step is added
once with its repeat count, and every figure scales by it. Events at the joins
count too: a repeat of a block follows the block's own end.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drive_sim.plant import quarter_car as qc
from life.fatigue import LoadHistory, fatigue_summary, turning_points
from life.mechanics import Segment
from life.settings import LifeSettings


CHANNELS = {"spring_force_N": qc.O_SPRING_F, "damper_force_N": qc.O_DAMPER_F, "tire_force_N": qc.O_TIRE_F,
            "travel_m": qc.O_TRAVEL}
"""The load channels whose whole history is kept (as turning points) for rainflow counting."""


def bin_edges(lo: float, hi: float, width: float) -> np.ndarray:
    """Edges lo, lo + w, …, hi of bins exactly `width` wide (the settings check the range is whole bins)."""
    n = max(1, int(round((hi - lo) / width)))
    return lo + width * np.arange(n + 1)


def _at_join(last: tuple[float, float], first: tuple[float, float], threshold: float) -> tuple[int, int]:
    """(bottoming, lift-off) events between a stretch ending at `last` and one starting at `first`,
    each a (travel, contact) sample: travel rising through `threshold`, contact going from 1 to 0."""
    return int(last[0] < threshold <= first[0]), int(last[1] == 1.0 and first[1] == 0.0)


@dataclass
class Summary:
    travel_hist_s: np.ndarray
    velocity_hist_s: np.ndarray
    outside_s: tuple[float, float]
    """Time with travel, and with velocity, outside the histogram ranges [s]."""
    tp: dict[str, np.ndarray]
    """Turning points of each of CHANNELS."""
    peak_compression_m: float
    peak_rebound_m: float
    peak_velocity_m_per_s: float
    peak_spring_force_N: float
    peak_damper_force_N: float
    peak_tire_force_N: float
    bottoming: int
    lift_offs: int
    airborne_s: float
    first: tuple[float, float]
    last: tuple[float, float]
    """(travel, contact) at the first and last sample, for events at the joins."""
    energy_damper_J: float
    energy_tire_J: float
    energy_friction_J: float
    duration_s: float
    revolutions: float
    motor_heat_w: float = 0.0
    """Mean motor losses over the segment [W] (set when its heat is handed over)."""

    @property
    def damper_heat_w(self) -> float:
        """Mean heat into the damper oil [W]: its dissipation and seal friction."""
        return (self.energy_damper_J + self.energy_friction_J) / self.duration_s if self.duration_s else 0.0


def summarize(seg: Segment, settings: LifeSettings) -> Summary:
    h = settings.histograms
    rows, w = seg.rows, seg.weights_s
    travel, vel = rows[:, qc.O_TRAVEL], rows[:, qc.O_TRAVEL_V]
    contact = rows[:, qc.O_CONTACT]
    t_hist, _ = np.histogram(travel, bins=bin_edges(*h.travel_range_m, h.travel_bin_m), weights=w)
    v_hist, _ = np.histogram(vel, bins=bin_edges(*h.velocity_range_m_per_s, h.velocity_bin_m_per_s), weights=w)
    out_t = (travel < h.travel_range_m[0]) | (travel > h.travel_range_m[1])
    out_v = (vel < h.velocity_range_m_per_s[0]) | (vel > h.velocity_range_m_per_s[1])
    thr = settings.bottoming_travel_m
    n = travel.size
    return Summary(
        travel_hist_s=t_hist, velocity_hist_s=v_hist, outside_s=(float(w[out_t].sum()), float(w[out_v].sum())),
        tp={name: turning_points(rows[:, col]) for name, col in CHANNELS.items()},
        peak_compression_m=float(travel.max()) if n else -math.inf,
        peak_rebound_m=float(travel.min()) if n else math.inf,
        peak_velocity_m_per_s=float(np.abs(vel).max()) if n else 0.0,
        peak_spring_force_N=float(np.abs(rows[:, qc.O_SPRING_F]).max()) if n else 0.0,
        peak_damper_force_N=float(np.abs(rows[:, qc.O_DAMPER_F]).max()) if n else 0.0,
        peak_tire_force_N=float(rows[:, qc.O_TIRE_F].max()) if n else -math.inf,
        bottoming=int(np.count_nonzero((travel[:-1] < thr) & (travel[1:] >= thr))),
        lift_offs=int(np.count_nonzero((contact[:-1] == 1.0) & (contact[1:] == 0.0))),
        airborne_s=float(w[contact == 0.0].sum()),
        first=(float(travel[0]), float(contact[0])) if n else (0.0, 1.0),
        last=(float(travel[-1]), float(contact[-1])) if n else (0.0, 1.0),
        energy_damper_J=seg.energy_damper_J, energy_tire_J=seg.energy_tire_J,
        energy_friction_J=seg.energy_friction_J, duration_s=seg.duration_s, revolutions=seg.revolutions)


def join(parts: list[Summary], settings: LifeSettings) -> Summary:
    """Consecutive summaries as one (a block of several revolutions)."""
    thr = settings.bottoming_travel_m
    joins = [_at_join(a.last, b.first, thr) for a, b in zip(parts, parts[1:])]
    inner_b, inner_l = sum(b for b, _ in joins), sum(lift for _, lift in joins)
    return Summary(
        travel_hist_s=sum(p.travel_hist_s for p in parts), velocity_hist_s=sum(p.velocity_hist_s for p in parts),
        outside_s=(sum(p.outside_s[0] for p in parts), sum(p.outside_s[1] for p in parts)),
        tp={name: turning_points(np.concatenate([p.tp[name] for p in parts])) for name in CHANNELS},
        peak_compression_m=max(p.peak_compression_m for p in parts),
        peak_rebound_m=min(p.peak_rebound_m for p in parts),
        peak_velocity_m_per_s=max(p.peak_velocity_m_per_s for p in parts),
        peak_spring_force_N=max(p.peak_spring_force_N for p in parts),
        peak_damper_force_N=max(p.peak_damper_force_N for p in parts),
        peak_tire_force_N=max(p.peak_tire_force_N for p in parts),
        bottoming=sum(p.bottoming for p in parts) + inner_b, lift_offs=sum(p.lift_offs for p in parts) + inner_l,
        airborne_s=sum(p.airborne_s for p in parts), first=parts[0].first, last=parts[-1].last,
        energy_damper_J=sum(p.energy_damper_J for p in parts), energy_tire_J=sum(p.energy_tire_J for p in parts),
        energy_friction_J=sum(p.energy_friction_J for p in parts),
        duration_s=sum(p.duration_s for p in parts), revolutions=sum(p.revolutions for p in parts),
        motor_heat_w=sum(p.motor_heat_w * p.duration_s for p in parts) / max(sum(p.duration_s for p in parts), 1e-12))


class Tally:
    """Summaries added in time order, each `repeat` times in a row."""

    def __init__(self, settings: LifeSettings) -> None:
        self.settings = settings
        h = settings.histograms
        self.travel_edges = bin_edges(*h.travel_range_m, h.travel_bin_m)
        self.velocity_edges = bin_edges(*h.velocity_range_m_per_s, h.velocity_bin_m_per_s)
        self.travel_hist_s = np.zeros(self.travel_edges.size - 1)
        self.velocity_hist_s = np.zeros(self.velocity_edges.size - 1)
        self.outside_s = np.zeros(2)
        self.histories = {name: LoadHistory() for name in CHANNELS}
        self.spring, self.damper = self.histories["spring_force_N"], self.histories["damper_force_N"]
        self.peak_compression_m, self.peak_rebound_m = -math.inf, math.inf
        self.peak_velocity_m_per_s = self.peak_spring_force_N = self.peak_damper_force_N = 0.0
        self.peak_tire_force_N = -math.inf
        self.bottoming = self.lift_offs = 0
        self.airborne_s = 0.0
        self.energy_damper_J = self.energy_tire_J = self.energy_friction_J = 0.0
        self.duration_s = self.revolutions = 0.0
        self.first: tuple[float, float] | None = None
        self.last: tuple[float, float] | None = None

    def add(self, s: Summary, repeat: int = 1) -> None:
        if repeat <= 0:
            return
        thr = self.settings.bottoming_travel_m
        if self.first is None:
            self.first = s.first
        if self.last is not None:
            b, lift = _at_join(self.last, s.first, thr)
            self.bottoming += b
            self.lift_offs += lift
        # each further copy follows the block's own end
        b, lift = _at_join(s.last, s.first, thr)
        self.bottoming += repeat * s.bottoming + (repeat - 1) * b
        self.lift_offs += repeat * s.lift_offs + (repeat - 1) * lift
        self.travel_hist_s += repeat * s.travel_hist_s
        self.velocity_hist_s += repeat * s.velocity_hist_s
        self.outside_s += repeat * np.asarray(s.outside_s)
        for name, h in self.histories.items():
            h.add(s.tp[name], repeat)
        self.peak_compression_m = max(self.peak_compression_m, s.peak_compression_m)
        self.peak_rebound_m = min(self.peak_rebound_m, s.peak_rebound_m)
        self.peak_velocity_m_per_s = max(self.peak_velocity_m_per_s, s.peak_velocity_m_per_s)
        self.peak_spring_force_N = max(self.peak_spring_force_N, s.peak_spring_force_N)
        self.peak_damper_force_N = max(self.peak_damper_force_N, s.peak_damper_force_N)
        self.peak_tire_force_N = max(self.peak_tire_force_N, s.peak_tire_force_N)
        self.airborne_s += repeat * s.airborne_s
        self.energy_damper_J += repeat * s.energy_damper_J
        self.energy_tire_J += repeat * s.energy_tire_J
        self.energy_friction_J += repeat * s.energy_friction_J
        self.duration_s += repeat * s.duration_s
        self.revolutions += repeat * s.revolutions
        self.last = s.last

    def merge(self, other: "Tally") -> None:
        """Append a later stretch (a step after the ones already here)."""
        thr = self.settings.bottoming_travel_m
        if other.first is None:
            return
        if self.last is not None:
            # the join between the two stretches: `other` counted its own start against nothing
            b, lift = _at_join(self.last, other.first, thr)
            self.bottoming += b
            self.lift_offs += lift
        else:
            self.first = other.first
        for name in ("bottoming", "lift_offs", "airborne_s", "energy_damper_J", "energy_tire_J",
                     "energy_friction_J", "duration_s", "revolutions"):
            setattr(self, name, getattr(self, name) + getattr(other, name))
        self.outside_s += other.outside_s
        self.travel_hist_s += other.travel_hist_s
        self.velocity_hist_s += other.velocity_hist_s
        for name, h in self.histories.items():
            h.extend(other.histories[name])
        self.peak_compression_m = max(self.peak_compression_m, other.peak_compression_m)
        self.peak_rebound_m = min(self.peak_rebound_m, other.peak_rebound_m)
        for name in ("peak_velocity_m_per_s", "peak_spring_force_N", "peak_damper_force_N", "peak_tire_force_N"):
            setattr(self, name, max(getattr(self, name), getattr(other, name)))
        self.last = other.last

    def as_dict(self) -> dict:
        s = self.settings
        spring = fatigue_summary(self.spring, s.fatigue.spring, s.histograms.force_range_bins)
        damper = fatigue_summary(self.damper, s.fatigue.damper, s.histograms.force_range_bins)
        return {
            "duration_s": self.duration_s, "revolutions": self.revolutions,
            "peak_compression_m": self.peak_compression_m, "peak_rebound_m": self.peak_rebound_m,
            "peak_travel_velocity_m_per_s": self.peak_velocity_m_per_s,
            "peak_spring_force_N": self.peak_spring_force_N, "peak_damper_force_N": self.peak_damper_force_N,
            "peak_tire_force_N": self.peak_tire_force_N,
            "bottoming_events": self.bottoming, "bottoming_travel_m": s.bottoming_travel_m,
            "lift_offs": self.lift_offs, "airborne_s": self.airborne_s,
            "energy_damper_J": self.energy_damper_J, "energy_tire_J": self.energy_tire_J,
            "energy_friction_J": self.energy_friction_J,
            "damage_spring": spring["damage"], "damage_damper": damper["damage"],
            "fatigue": {"spring": spring, "damper": damper},
            "travel_histogram": {"edges_m": self.travel_edges.tolist(), "time_s": self.travel_hist_s.tolist()},
            "velocity_histogram": {"edges_m_per_s": self.velocity_edges.tolist(),
                                   "time_s": self.velocity_hist_s.tolist()},
            "travel_outside_histogram_s": float(self.outside_s[0]),
            "velocity_outside_histogram_s": float(self.outside_s[1]),
        }
