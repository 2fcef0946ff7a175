"""What the truth suites share: the rigs the run files describe, a case's spec, and a simulated case."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..io import Recording

QUARTER_CAR = {"type": "quarter_car", "m1_kg": 15.0, "m2_kg": 2.5, "spring": {"k_N_per_m": 30000.0},
               "damper": {"c_compression_Ns_per_m": 900.0, "c_rebound_Ns_per_m": 1800.0},
               "tire": {"model": "point", "k_N_per_m": 120000.0, "c_Ns_per_m": 60.0, "radius_m": 0.36}}
FRONT_FORK = {"type": "front_fork", "m1_kg": 20.0, "m2_kg": 2.5, "l1_m": 0.8, "l2_m": 0.6, "l3_m": 0.55,
              "alpha0_deg": 0.0, "gamma0_deg": 20.0, "spring": {"k_N_per_m": 20000.0},
              "damper": {"c_compression_Ns_per_m": 600.0, "c_rebound_Ns_per_m": 1200.0},
              "tire": {"model": "point", "k_N_per_m": 100000.0, "c_Ns_per_m": 60.0, "radius_m": 0.36}}
SWINGARM = {"type": "swingarm", "m1_kg": 90.0, "m2_kg": 20.0, "l2_m": 0.8, "a_m": [0.9, 0.0], "b_m": [1.1, -0.06],
            "c_m": [1.5, -0.1], "s_m": [1.05, 0.26], "spring": {"k_N_per_m": 95000.0},
            "damper": {"c_compression_Ns_per_m": 3000.0, "c_rebound_Ns_per_m": 6000.0},
            "tire": {"model": "point", "k_N_per_m": 200000.0, "c_Ns_per_m": 200.0, "radius_m": 0.3}}
RIGS = {"quarter_car": QUARTER_CAR, "front_fork": FRONT_FORK, "swingarm": SWINGARM}


@dataclass(frozen=True)
class Spec:
    name: str
    expected: tuple[str, ...]
    """library classes to be named; ('none',), ('unexplained',), or ('data:drum_order:1',)"""
    hidden: tuple[str, ...]
    rig: str = "quarter_car"
    speed_kmh: float = 20.0
    rate_hz: float = 1000.0
    revolutions: float = 4.0
    cam_height: tuple[float, float] = (0.02, 0.04)
    model: str = "first"
    """the truth simulator: `first` (`truth.model`) or `second` (`truth.second`, written apart from it)"""
    extras: tuple[str, ...] = ()
    """columns beside the travel (`truth.second`): decoys, consequences, an unlisted force"""


@dataclass
class IndependentCase:
    spec: Spec
    seed: int
    run: dict
    """the run file the tool is given"""
    t: np.ndarray
    channels: dict[str, np.ndarray]
    rate_hz: float
    truth: dict

    extra: dict[str, np.ndarray] = field(default_factory=dict)
    """columns beside the measured channels (`Spec.extras`)"""

    def recording(self):
        return Recording(f"truth:{self.spec.name}:{self.seed}", "run", np.round(self.t * 1e9).astype(np.int64),
                         dict(self.channels), extra=dict(self.extra))

    def correct(self, verdict: str, top: tuple[str, ...] | None) -> bool:
        e = self.spec.expected
        if e == ("none",):
            return verdict == "none"
        if e == ("unexplained",):
            return verdict == "unexplained"
        return verdict != "none" and top is not None and set(e) <= set(top)


DRUM_RADIUS_M = 0.5305


def draw_drum(spec: Spec, rng: np.random.Generator) -> tuple[float, list[dict], dict]:
    """One case's drum, drawn alike for both truth models (only the models are written apart): its
    circumference [m], one or two cosine cams spread round it, and the drum section of the run file."""
    circ = 2 * math.pi * DRUM_RADIUS_M
    n_cams = int(rng.integers(1, 3))
    cams = []
    for i in range(n_cams):
        length = float(rng.uniform(0.12, 0.25))
        cams.append({"shape": "cosine", "height_m": float(rng.uniform(*spec.cam_height)), "length_m": length,
                     "s0_m": float(i * circ / n_cams + rng.uniform(0.1, circ / n_cams - length - 0.1))})
    return circ, cams, {"speed_kmh": spec.speed_kmh, "radius_m": DRUM_RADIUS_M}
