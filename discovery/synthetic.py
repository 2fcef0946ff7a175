"""Synthetic measured runs with one hidden effect: the test and benchmark cases of the discovery.

A case is the baseline run file (the one the tool is given) and a "truth" run that
differs from it by one hidden effect with a random magnitude, or by nothing (null
case), or by something outside the library (a drum runout, an obstacle the run file
does not list). The truth is simulated by the plant at its default step, the
recording starts at a random moment after the first revolution, is sampled at a
random rate with a random time origin, and gets white noise whose level is set
from the hidden effect's own signature (signal-to-noise 3..8), so that every case
is decidable in principle but none is trivial.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from .effects import (
    GAS_CHAMBER_L_M,
    LIBRARY,
    OIL_COOLING_W_PER_K,
    OIL_HEAT_CAPACITY_J_PER_K,
)
from .io import Recording

SPEEDS_KMH = (12.0, 18.0, 20.0, 25.0, 35.0, 40.0, 45.0)
NULL, RUNOUT, OBSTACLE = "none", "drum_runout", "unlisted_obstacle"
OUT_OF_LIBRARY = (RUNOUT, OBSTACLE)


@dataclass
class Case:
    hidden: str
    """an effect id, 'none', or an out-of-library cause"""
    truth: dict[str, float]
    """the hidden parameters (dotted paths, SI)"""
    primary: str | None
    """the parameter a test checks, or None for effects without one"""
    run: dict
    """the run file the tool is given (plain data, YAML-able)"""
    t: np.ndarray
    """recorded time [s] (random origin)"""
    channels: dict[str, np.ndarray]
    noise_m: float
    rate_hz: float
    start_s: float
    seed: int
    expected: str = field(init=False)

    def __post_init__(self):
        self.expected = ("explained" if self.hidden in LIBRARY else
                         "none" if self.hidden == NULL else "unexplained")

    def write(self, directory: str | Path, stem: str = "case") -> tuple[Path, Path]:
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        csv_path, run_path = d / f"{stem}.csv", d / f"{stem}.yaml"
        names = [f"{k}_m" for k in self.channels]
        with csv_path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["time_s", *names])
            for i in range(self.t.size):
                w.writerow([f"{self.t[i]:.6f}", *(f"{self.channels[k][i]:.7g}" for k in self.channels)])
        run_path.write_text(yaml.safe_dump(self.run, sort_keys=False))
        return csv_path, run_path

    def recording(self):
        t_ns = np.round(self.t * 1e9).astype(np.int64)
        return Recording(f"synthetic:{self.hidden}:{self.seed}", "run", t_ns, dict(self.channels))


def base_run(rng: np.random.Generator, speed_kmh: float | None = None) -> dict:
    """The SPEC §6 quarter car, with random speed and 1-3 cosine cams spread over the drum."""
    radius = 0.5305
    circ = 2 * math.pi * radius
    n_cams = int(rng.integers(1, 4))
    cams, slots = [], np.sort(rng.permutation(6)[:n_cams])
    for k in slots:
        length = float(rng.uniform(0.12, 0.30))
        s0 = float(k * circ / 6 + rng.uniform(0.0, circ / 6 - length - 0.01))
        cams.append({"shape": "cosine", "height_m": float(rng.uniform(0.015, 0.05)), "length_m": length, "s0_m": s0})
    return {
        "rig": {"type": "quarter_car", "m1_kg": 15.0, "m2_kg": 2.5, "spring": {"k_N_per_m": 30000.0},
                "damper": {"c_compression_Ns_per_m": 900.0, "c_rebound_Ns_per_m": 1800.0},
                "tire": {"model": "point", "k_N_per_m": 120000.0, "c_Ns_per_m": 60.0, "radius_m": 0.36}},
        "drum": {"speed_kmh": float(speed_kmh if speed_kmh is not None else rng.choice(SPEEDS_KMH)), "radius_m": radius},
        "cams": cams,
    }


def hidden_values(effect: str, rng: np.random.Generator, run: dict, base_travel_max: float) -> tuple[dict, str | None]:
    """Random hidden parameters for `effect` (dotted paths), and the one a test recovers."""
    k = run["rig"]["spring"]["k_N_per_m"]
    c = run["rig"]["damper"]["c_compression_Ns_per_m"]
    if effect == "tire_enveloping":
        return {"effects.tire_enveloping.model": "area"}, None
    if effect == "wheel_lift":
        return {"effects.wheel_lift": {}}, None
    if effect == "frame_coupling":
        return {"effects.frame_coupling.gain": float(rng.uniform(0.3, 1.5))}, "effects.frame_coupling.gain"
    if effect == "tire_damping":
        return {"effects.tire_damping.c_Ns_per_m": float(rng.uniform(300, 1500))}, "effects.tire_damping.c_Ns_per_m"
    if effect == "coulomb_friction":
        return {"effects.coulomb_friction.F_c_N": float(rng.uniform(10, 60))}, "effects.coulomb_friction.F_c_N"
    if effect == "gas_spring":
        p0a = float(rng.uniform(0.3, 1.5)) * k * GAS_CHAMBER_L_M / 1.4
        return {"effects.gas_spring.p0A_N": p0a, "effects.gas_spring.L_m": GAS_CHAMBER_L_M,
                "effects.gas_spring.gamma": 1.4}, "effects.gas_spring.p0A_N"
    if effect == "bump_stop":
        return {"effects.bump_stop.k_N_per_m": float(rng.uniform(2, 10)) * k,
                "effects.bump_stop.x0_m": float(rng.uniform(0.4, 0.75)) * base_travel_max,
                "effects.bump_stop.k3_N_per_m3": 0.0}, "effects.bump_stop.k_N_per_m"
    if effect == "damper_compliance":
        tau = float(rng.uniform(0.003, 0.02))
        return {"effects.damper_compliance.k_s_N_per_m": c / tau}, "effects.damper_compliance.k_s_N_per_m"
    if effect == "temperature_fade":
        return {"effects.temperature_fade.alpha_per_K": float(rng.uniform(0.01, 0.04)),
                "effects.temperature_fade.C_J_per_K": OIL_HEAT_CAPACITY_J_PER_K,
                "effects.temperature_fade.G_W_per_K": OIL_COOLING_W_PER_K,
                "effects.temperature_fade.T0_C": 20.0}, "effects.temperature_fade.alpha_per_K"
    if effect == "speed_error":
        f = float(rng.uniform(0.005, 0.03)) * float(rng.choice([-1.0, 1.0]))
        return {"effects.speed_error.factor": 1.0 + f}, "effects.speed_error.factor"
    if effect == "sensor_lag":
        return {"effects.sensor_lag.tau_s": float(rng.uniform(0.003, 0.02))}, "effects.sensor_lag.tau_s"
    raise ValueError(f"unknown effect {effect!r}")


def _apply(run: dict, values: dict) -> dict:
    from drive_sim.plant.config import RunConfig
    return RunConfig.model_validate(run).with_values(values).model_dump(exclude_none=True)


def make_case(hidden: str, seed: int, duration_s: float = 3.0, rate_hz: float | None = None,
              speed_kmh: float | None = None, snr: float | None = None, channels: tuple[str, ...] | None = None) -> Case:
    """One synthetic recording: the baseline run plus `hidden` (an effect id, 'none', or out-of-library).

    Draws are repeated (same seed stream) until the hidden truth settles into motion that
    repeats with the drum: a wheel that hops chaotically has no drum phase to align with,
    on the rig as here, and is left out of the suite (docs/discovery.md, deviations).
    """
    rng = np.random.default_rng(seed)
    for _ in range(20):
        case = _draw(hidden, rng, seed, duration_s, rate_hz, speed_kmh, snr, channels)
        if case is not None:
            return case
    raise RuntimeError(f"no periodic case for {hidden!r} from seed {seed}")


def _draw(hidden, rng, seed, duration_s, rate_hz, speed_kmh, snr, channels) -> Case | None:
    from drive_sim.plant.config import RunConfig
    from drive_sim.plant.simulate import simulate

    given = base_run(rng, speed_kmh)
    circ = 2 * math.pi * given["drum"]["radius_m"]
    period = circ / (given["drum"]["speed_kmh"] / 3.6)
    start = float(rng.uniform(max(period, 1.0), max(period, 1.0) + period))
    total = start + duration_s + period + 0.1
    base_cfg = RunConfig.model_validate(given)
    base = simulate(base_cfg, total)
    travel_max = float(base.travel.max())

    truth_run, truth, primary = given, {}, None
    if hidden in LIBRARY:
        truth, primary = hidden_values(hidden, rng, given, travel_max)
        truth_run = _apply(given, truth)
    elif hidden == RUNOUT:
        # an eccentric drum: once-per-revolution road height, exactly a cosine cam one circumference long
        h = float(rng.uniform(0.002, 0.006))
        truth = {"runout_m": h}
        truth_run = {**given, "cams": given["cams"] + [{"shape": "cosine", "height_m": h, "length_m": circ, "s0_m": 0.0}]}
    elif hidden == OBSTACLE:
        s0 = _clear_spot(given["cams"], circ, 0.08, rng)
        h = float(rng.uniform(0.005, 0.015))
        truth = {"obstacle_height_m": h, "obstacle_s0_m": s0}
        truth_run = {**given, "cams": given["cams"] + [{"shape": "cosine", "height_m": h, "length_m": 0.08, "s0_m": s0}]}
    elif hidden != NULL:
        raise ValueError(f"unknown hidden cause {hidden!r}")
    sim = simulate(RunConfig.model_validate(truth_run), total) if truth_run is not given else base

    rate = float(rate_hz if rate_hz is not None else rng.uniform(200.0, 2000.0))
    n = int(duration_s * rate)
    ts = start + np.arange(n) / rate
    chans = channels or (("travel",) if rng.uniform() < 0.7 else ("travel", "sprung", "unsprung"))
    clean = {c: np.interp(ts, sim.t, getattr(sim, c)) for c in chans}
    if hidden == NULL:
        noise = float(rng.uniform(2e-4, 1e-3))
    else:
        sig = float(np.sqrt(np.mean((clean["travel"] - np.interp(ts, base.t, base.travel)) ** 2)))
        noise = sig / float(snr if snr is not None else rng.uniform(3.0, 8.0))
    if hidden not in ("temperature_fade", "speed_error"):  # those two drift on purpose
        next_rev = np.interp(ts + period, sim.t, sim.travel)
        if np.sqrt(np.mean((next_rev - clean["travel"]) ** 2)) > 0.2 * noise:
            return None
    data = {c: v + rng.normal(0.0, noise, v.size) for c, v in clean.items()}
    t0 = float(rng.uniform(0.0, 1000.0))
    return Case(hidden, truth, primary, given, t0 + np.arange(n) / rate, data, noise, rate, start, seed)


def _clear_spot(cams: list[dict], circ: float, length: float, rng: np.random.Generator) -> float:
    """An arc position for an extra obstacle at least 0.1 m clear of every listed cam (circularly)."""
    for _ in range(500):
        s0 = float(rng.uniform(0.0, circ - length))
        clear = True
        for c in cams:
            gap_after = (s0 - (c["s0_m"] + c["length_m"])) % circ
            gap_before = (c["s0_m"] - (s0 + length)) % circ
            if min(gap_after, gap_before) < 0.1 or (s0 - c["s0_m"]) % circ < c["length_m"]:
                clear = False
        if clear:
            return s0
    raise ValueError("no clear spot on the drum for an extra obstacle")


def suite(n_per_effect: int = 2, n_null: int = 4, n_out: int = 4, duration_s: float = 10.0,
          rate_hz: float | None = None, seed0: int = 1000) -> list[tuple[str, int, float, float | None]]:
    """The benchmark's case list: (hidden, seed, duration, rate)."""
    cases = []
    seed = seed0
    for e in LIBRARY:
        for _ in range(n_per_effect):
            cases.append((e, seed, duration_s, rate_hz))
            seed += 1
    for _ in range(n_null):
        cases.append((NULL, seed, duration_s, rate_hz))
        seed += 1
    for i in range(n_out):
        cases.append((OUT_OF_LIBRARY[i % 2], seed, duration_s, rate_hz))
        seed += 1
    return cases
