"""The independent suite: cases simulated by `truth.model`, each with the class the tool should name.

A case is correct when the tool's top finding names its class (both classes for a case
with two hidden effects), `data:drum_order:1` for an eccentric drum, `unexplained` for an
obstacle the run file does not list, and `none` when nothing is hidden. Recordings are
3–5 drum revolutions at 200 Hz (a video tracker, as in the thesis) to 1 kHz, with white
noise at a signal-to-noise ratio of 3–6 against what the hidden effect changes.
"""
from __future__ import annotations

import math

import numpy as np

from .cases import RIGS, IndependentCase, Spec, draw_drum
from .model import Truth, simulate_truth

SPECS = (
    Spec("ring enveloping", ("tire_enveloping",), ("ring_enveloping",), speed_kmh=25.0),
    Spec("elliptical cams", ("tire_enveloping",), ("elliptic_cams",), speed_kmh=20.0),
    Spec("polytropic air spring", ("gas_spring",), ("polytropic_air",)),
    Spec("elastomer bump stop", ("bump_stop",), ("elastomer_stop",), cam_height=(0.035, 0.05)),
    Spec("Stribeck friction", ("coulomb_friction",), ("stribeck",), speed_kmh=12.0),
    Spec("Bouc-Wen mount", ("damper_compliance",), ("bouc_wen",)),
    Spec("tire lifts at 45 km/h", ("wheel_lift",), ("unilateral_tire",), speed_kmh=45.0, cam_height=(0.04, 0.05),
         revolutions=5.0),
    Spec("stiffer tire damping", ("tire_damping",), ("tire_damping",), speed_kmh=35.0),
    Spec("exponential fade, two heat nodes", ("temperature_fade",), ("fade",), speed_kmh=35.0, revolutions=5.0),
    Spec("drum speed with ripple", ("speed_error",), ("speed_ripple",), revolutions=5.0),
    Spec("2nd-order sensor at 200 Hz", ("sensor_lag",), ("sensor_2nd_order",), rate_hz=200.0),
    Spec("friction + air spring", ("coulomb_friction", "gas_spring"), ("stribeck", "polytropic_air"),
         speed_kmh=12.0),
    Spec("enveloping + sensor filter", ("tire_enveloping", "sensor_lag"), ("ring_enveloping", "sensor_2nd_order"),
         speed_kmh=25.0),
    Spec("front fork, Stribeck friction", ("coulomb_friction",), ("stribeck",), rig="front_fork", speed_kmh=12.0),
    Spec("swingarm, elastomer stop, 200 Hz", ("bump_stop",), ("elastomer_stop",), rig="swingarm", rate_hz=200.0,
         cam_height=(0.03, 0.045)),
    Spec("eccentric drum", ("data:drum_order:1",), ("runout",)),
    Spec("unlisted obstacle", ("unexplained",), ("obstacle",)),
    Spec("nothing hidden", ("none",), ()),
    Spec("nothing hidden, fork at 200 Hz", ("none",), (), rig="front_fork", rate_hz=200.0, revolutions=3.0),
)


def _hidden(name: str, rng: np.random.Generator, rig: dict, circ: float, cams: list[dict]) -> dict:
    k, c = rig["spring"]["k_N_per_m"], rig["damper"]["c_compression_Ns_per_m"]
    n_eq = 9.81 * (rig["m1_kg"] + rig["m2_kg"])
    if name == "ring_enveloping":
        return {"radius_m": float(rng.uniform(0.25, 0.4))}
    if name == "elliptic_cams":
        return {"a_m": float(rng.uniform(0.08, 0.12)), "b_m": 0.35, "c": float(rng.uniform(1.6, 2.4)),
                "spacing_m": float(rng.uniform(0.04, 0.08))}
    if name == "polytropic_air":
        area = 1e-3
        length = float(rng.uniform(0.08, 0.3))
        return {"A_m2": area, "V0_m3": area * length, "n": float(rng.uniform(1.1, 1.3)),
                "p0_Pa": float(rng.uniform(0.5, 1.2)) * k * length / 1.2 / area}
    if name == "elastomer_stop":
        return {"x0_m": float(rng.uniform(0.004, 0.008)), "k_N_per_m2": float(rng.uniform(2e6, 6e6)) * k / 3e4,
                "d_m": 0.01}
    if name == "stribeck":
        fc = float(rng.uniform(0.02, 0.05)) * n_eq
        return {"F_c_N": fc, "F_s_N": 1.6 * fc, "v_s_m_per_s": 0.02, "sigma2_Ns_per_m": 0.05 * c}
    if name == "bouc_wen":
        return {"k_N_per_m": c / float(rng.uniform(0.006, 0.015)), "alpha": 0.5, "z_y_m": 0.002, "n": 2.0,
                "beta": 0.5, "gamma": 0.5}
    if name == "unilateral_tire":
        return {}
    if name == "tire_damping":
        return {"c_Ns_per_m": float(rng.uniform(500, 1200))}
    if name == "fade":
        return {"beta_per_K": float(rng.uniform(0.02, 0.04)), "C_oil_J_per_K": 8.0, "C_body_J_per_K": 60.0,
                "G_ob_W_per_K": 0.5, "G_amb_W_per_K": 0.5}
    if name == "speed_ripple":
        return {"factor": 1 + float(rng.choice([-1, 1])) * float(rng.uniform(0.01, 0.03)), "ripple": 0.004}
    if name == "sensor_2nd_order":
        return {"f_c_hz": float(rng.uniform(8.0, 20.0))}
    if name == "runout":
        return {"e_m": float(rng.uniform(0.002, 0.004)), "phase_rad": float(rng.uniform(0, 2 * math.pi))}
    if name == "obstacle":
        s0 = (cams[-1]["s0_m"] + cams[-1]["length_m"] + 0.3) % (circ - 0.1)
        return {"s0_m": s0, "length_m": 0.08, "height_m": float(rng.uniform(0.008, 0.015))}
    raise ValueError(f"unknown hidden effect {name!r}")


def make_independent(spec: Spec, seed: int) -> IndependentCase:
    """Simulate one case with its truth model (`truth.second_suite` for the second); noise from what the
    hidden effect changes."""
    if spec.model == "second":
        from .second_suite import make_second

        return make_second(spec, seed)
    rng = np.random.default_rng(seed)
    rig = RIGS[spec.rig]
    circ, cams, drum = draw_drum(spec, rng)
    hidden = {h: _hidden(h, rng, rig, circ, cams) for h in spec.hidden}
    period = circ / (spec.speed_kmh / 3.6)
    start = 1.5 + float(rng.uniform(0, period))
    duration = spec.revolutions * period
    total = start + duration + 0.05
    out_rate = max(2000.0, spec.rate_hz)
    sim = simulate_truth(Truth(rig, drum, cams, hidden), total, out_rate)
    ts = start + np.arange(int(duration * spec.rate_hz)) / spec.rate_hz
    clean = {c: np.interp(ts, sim["t"], sim[c]) for c in ("travel",)}
    if hidden:
        ref = simulate_truth(Truth(rig, drum, cams, {}), total, out_rate)
        sig = float(np.sqrt(np.mean((clean["travel"] - np.interp(ts, ref["t"], ref["travel"])) ** 2)))
        noise = sig / float(rng.uniform(3.0, 6.0))
    else:
        noise = float(rng.uniform(2e-4, 6e-4))
    chans = {c: v + rng.normal(0, noise, v.size) for c, v in clean.items()}
    run = {"rig": rig, "drum": drum, "cams": cams}
    return IndependentCase(spec, seed, run, ts - ts[0] + float(rng.uniform(0, 100)), chans, spec.rate_hz,
                           {"hidden": hidden, "noise_m": noise, "start_s": start})


def independent_suite(seed0: int = 5000, models: tuple[str, ...] = ("first", "second")) -> list[tuple[Spec, int]]:
    """Every case of the named truth models with its seed (the second model's seeds from seed0 + 1000)."""
    from .second_suite import SECOND_SPECS

    out = []
    if "first" in models:
        out += [(spec, seed0 + i) for i, spec in enumerate(SPECS)]
    if "second" in models:
        out += [(spec, seed0 + 1000 + i) for i, spec in enumerate(SECOND_SPECS)]
    return out
