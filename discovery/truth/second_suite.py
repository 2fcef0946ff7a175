"""The second truth model's cases (`truth.second`): other effect forms, extra and decoy columns, null cases
on every rig.

A case's recording is the travel with white noise at a signal-to-noise ratio of 3–6 against what the
hidden effect changes (null cases: 0.2–0.6 mm), and the extra columns its spec asks for:

- `decoy`: `aux_V`, a voltage of white noise that nothing depends on;
- `temperature`: `room_temp_C`, a slow drift with noise;
- `accel`: `sprung_acc_m_s2`, the sprung mass's acceleration with noise (a consequence of the motion:
  it correlates with the travel but drives nothing);
- `shaker`: `shaker_N`, a measured force between the masses the run file does not list (it acts).
"""
from __future__ import annotations

import math

import numpy as np

from .second import Second, simulate_second, static_load
from .cases import RIGS, IndependentCase, Spec, draw_drum


def _s(name, expected, hidden, **kw) -> Spec:
    return Spec(name, expected, hidden, model="second", **kw)


LIFT = (0.012, 0.022)
SECOND_SPECS = (
    _s("Hertzian tire lifts at 45 km/h", ("wheel_lift",), ("hertz_tire",), speed_kmh=45.0, cam_height=LIFT,
       revolutions=5.0),
    _s("Hertzian tire lifts at 45 km/h, fork", ("wheel_lift",), ("hertz_tire",), rig="front_fork", speed_kmh=45.0,
       cam_height=LIFT, revolutions=5.0),
    _s("Hertzian tire lifts at 45 km/h, 200 Hz, decoy", ("wheel_lift",), ("hertz_tire",), speed_kmh=45.0,
       cam_height=LIFT, revolutions=5.0, rate_hz=200.0, extras=("decoy",)),
    _s("Gaussian footprint", ("tire_enveloping",), ("gauss_envelope",), speed_kmh=25.0),
    _s("triangular footprint, fork", ("tire_enveloping",), ("triangle_envelope",), rig="front_fork", speed_kmh=20.0),
    _s("Gaussian footprint, decoy and temperature", ("tire_enveloping",), ("gauss_envelope",), speed_kmh=30.0,
       extras=("decoy", "temperature")),
    _s("isothermal air spring", ("gas_spring",), ("isothermal_air",)),
    _s("isothermal air spring, swingarm", ("gas_spring",), ("isothermal_air",), rig="swingarm",
       cam_height=(0.03, 0.045)),
    _s("exponential stop, fork", ("bump_stop",), ("exp_stop",), rig="front_fork", cam_height=(0.035, 0.05)),
    _s("exponential stop, accelerometer", ("bump_stop",), ("exp_stop",), cam_height=(0.035, 0.05),
       extras=("accel",)),
    _s("Dahl friction", ("coulomb_friction",), ("dahl_friction",), speed_kmh=12.0),
    _s("Dahl friction, swingarm 200 Hz", ("coulomb_friction",), ("dahl_friction",), rig="swingarm", speed_kmh=12.0,
       rate_hz=200.0, cam_height=(0.03, 0.045)),
    _s("transport delay", ("sensor_lag",), ("delay",)),
    _s("transport delay, fork 200 Hz", ("sensor_lag",), ("delay",), rig="front_fork", rate_hz=200.0),
    _s("drum slip with drift", ("speed_error",), ("drum_slip",), revolutions=5.0),
    _s("stiffening bushing", ("damper_compliance",), ("bushing",), speed_kmh=25.0),
    _s("asymmetric tire damping", ("tire_damping",), ("asym_tire_damping",), speed_kmh=35.0),
    _s("oval drum", ("data:drum_order:2",), ("ovality",)),
    _s("unlisted shaker force, decoy", ("channel:shaker_N",), ("shaker",), extras=("shaker", "decoy")),
    _s("Dahl friction + transport delay", ("coulomb_friction", "sensor_lag"), ("dahl_friction", "delay"),
       speed_kmh=12.0),
    _s("Gaussian footprint + exponential stop", ("tire_enveloping", "bump_stop"), ("gauss_envelope", "exp_stop"),
       speed_kmh=25.0, cam_height=(0.035, 0.05)),
    _s("nothing hidden", ("none",), ()),
    _s("nothing hidden, 200 Hz, decoy and temperature", ("none",), (), rate_hz=200.0,
       extras=("decoy", "temperature")),
    _s("nothing hidden, fork", ("none",), (), rig="front_fork"),
    _s("nothing hidden, fork, accelerometer", ("none",), (), rig="front_fork", extras=("accel",), speed_kmh=30.0),
    _s("nothing hidden, swingarm", ("none",), (), rig="swingarm"),
    _s("nothing hidden, swingarm 200 Hz, decoy", ("none",), (), rig="swingarm", rate_hz=200.0, extras=("decoy",)),
)


def _hidden(name: str, rng: np.random.Generator, rig: dict) -> dict:
    k, c = rig["spring"]["k_N_per_m"], rig["damper"]["c_compression_Ns_per_m"]
    n_eq = static_load(rig)
    if name == "hertz_tire":
        return {}
    if name == "gauss_envelope":
        return {"sigma_m": float(rng.uniform(0.02, 0.04))}
    if name == "triangle_envelope":
        return {"half_length_m": float(rng.uniform(0.06, 0.1))}
    if name == "isothermal_air":
        length = float(rng.uniform(0.06, 0.2))
        return {"L_m": length, "p0A_N": float(rng.uniform(0.5, 1.2)) * k * length}
    if name == "exp_stop":
        return {"x0_m": float(rng.uniform(0.004, 0.008)), "d_m": float(rng.uniform(0.002, 0.004)),
                "F0_N": float(rng.uniform(0.02, 0.05)) * n_eq}
    if name == "dahl_friction":
        fc = float(rng.uniform(0.03, 0.06)) * n_eq
        return {"F_c_N": fc, "sigma_N_per_m": fc / float(rng.uniform(3e-4, 8e-4))}
    if name == "bushing":
        return {"k0_N_per_m": c / float(rng.uniform(0.006, 0.015)), "delta0_m": float(rng.uniform(0.001, 0.003))}
    if name == "asym_tire_damping":
        return {"c_comp_Ns_per_m": float(rng.uniform(600, 1200)), "c_ext_Ns_per_m": float(rng.uniform(200, 500))}
    if name == "delay":
        return {"d_s": float(rng.uniform(0.006, 0.015))}
    if name == "drum_slip":
        return {"factor": 1 + float(rng.choice([-1, 1])) * float(rng.uniform(0.01, 0.025)),
                "drift_per_s": float(rng.choice([-1, 1])) * 0.001}
    if name == "ovality":
        return {"e_m": float(rng.uniform(0.0015, 0.003)), "phase_rad": float(rng.uniform(0, 2 * math.pi))}
    if name == "shaker":
        return {"gain": 1.0}
    raise ValueError(f"unknown hidden effect {name!r}")


def make_second(spec: Spec, seed: int) -> IndependentCase:
    """Simulate one case with the second truth model, its extra columns and its noise.

    As for the kernel's synthetic cases, cams are drawn again (same seed stream) while the truth does
    not repeat with the drum (a wheel hopping chaotically has no drum phase to align with), and for
    a lifting tire while the wheel does not leave the road.
    """
    rng = np.random.default_rng(seed)
    for _ in range(MAX_DRAWS):
        case = _draw(spec, seed, rng)
        if case is not None:
            return case
    raise RuntimeError(f"no periodic case for {spec.name!r} from seed {seed}")


MAX_DRAWS = 8
DRIFTING = ("drum_slip", "shaker")
"""Hidden causes that do not repeat with the drum on purpose."""


def _draw(spec: Spec, seed: int, rng: np.random.Generator) -> IndependentCase | None:
    rig = RIGS[spec.rig]
    circ, cams, drum = draw_drum(spec, rng)
    hidden = {h: _hidden(h, rng, rig) for h in spec.hidden}
    period = circ / (spec.speed_kmh / 3.6)
    start = 1.5 + float(rng.uniform(0, period))
    duration = spec.revolutions * period
    total = start + duration + period + 0.05
    n = int(duration * spec.rate_hz)
    ts = start + np.arange(n) / spec.rate_hz
    forces = None
    if "shaker" in spec.extras:
        tf = np.arange(int(total * 1000) + 1) / 1000.0
        # two incommensurate tones and a slow sweep: nothing that repeats with the drum
        forces = {"shaker_N": 0.05 * static_load(rig) * (np.sin(2 * math.pi * 6.7 * tf)
                                                         + 0.6 * np.sin(2 * math.pi * (1.3 + 0.2 * tf) * tf + 1.0))}
    truth = Second(rig, drum, cams, hidden)
    sim = simulate_second(truth, total, forces, 1000.0, 0.0)
    delay = hidden.get("delay", {}).get("d_s", 0.0)
    clean = np.interp(ts - delay, sim["t"], sim["travel"])
    if hidden:
        ref = simulate_second(Second(rig, drum, cams, {}), total)
        noise = float(np.sqrt(np.mean((clean - np.interp(ts, ref["t"], ref["travel"])) ** 2))) / float(
            rng.uniform(3.0, 6.0))
    else:
        noise = float(rng.uniform(2e-4, 6e-4))
    if not any(d in hidden for d in DRIFTING):
        again = np.interp(ts + period - delay, sim["t"], sim["travel"])
        if np.sqrt(np.mean((again - clean) ** 2)) > 0.2 * noise:
            return None
    airborne = float(np.mean(np.interp(ts, sim["t"], sim["airborne"].astype(float)) > 0.5))
    if "hertz_tire" in hidden and airborne == 0.0:
        return None
    extra = {}
    for x in spec.extras:
        if x == "decoy":
            extra["aux_V"] = rng.normal(2.5, 0.3, n)
        elif x == "temperature":
            extra["room_temp_C"] = 24.0 + 0.3 * (ts - ts[0]) / max(ts[-1] - ts[0], 1.0) + rng.normal(0, 0.05, n)
        elif x == "accel":
            acc = np.gradient(np.gradient(sim["sprung"], sim["t"]), sim["t"])
            extra["sprung_acc_m_s2"] = np.interp(ts, sim["t"], acc) + rng.normal(0, 0.2, n)
        elif x == "shaker":
            extra["shaker_N"] = np.interp(ts, np.arange(forces["shaker_N"].size) / 1000.0, forces["shaker_N"])
    run = {"rig": rig, "drum": drum, "cams": cams}
    return IndependentCase(spec, seed, run, ts - ts[0] + float(rng.uniform(0, 100)),
                           {"travel": clean + rng.normal(0, noise, n)}, spec.rate_hz,
                           {"hidden": hidden, "noise_m": noise, "start_s": start, "airborne_share": airborne},
                           extra)
