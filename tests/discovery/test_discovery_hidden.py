"""Hidden effects: the discovery must name the effect, recover its parameter, and say `none` / `unexplained`.

Each case is a short synthetic recording (1.6 s at 35 km/h: 4.7 drum revolutions),
random cams, sample rate, start time and noise (signal-to-noise 3..8). The full
randomised suite (10 s at 1 kHz, every speed) is `camdrum bench discovery`.
"""
from __future__ import annotations

import math

import pytest

from discovery.discover import discover
from discovery.effects import LIBRARY
from discovery.problem import make_problem
from discovery.report import file_report
from discovery.synthetic import make_case
from drive_sim.plant.config import RunConfig

# relative tolerance on the recovered primary parameter, per effect
TOLERANCE = {
    "frame_coupling": 0.1, "tire_damping": 0.2, "coulomb_friction": 0.15, "gas_spring": 0.2,
    "bump_stop": 0.35, "damper_compliance": 0.3, "temperature_fade": 0.2, "speed_error": 0.002,
    "sensor_lag": 0.2,
}


def _run(hidden: str, seed: int, candidates=None, **kw):
    case = make_case(hidden, seed, duration_s=kw.pop("duration_s", 1.6), speed_kmh=kw.pop("speed_kmh", 35.0), **kw)
    pb = make_problem(case.recording(), RunConfig.model_validate(case.run))
    return case, discover(pb, candidates=candidates), pb


def test_every_candidate_is_fitted_and_the_hidden_friction_named():
    """The whole library on one recording: nothing screened out, every form fitted."""
    case, res, _ = _run("coulomb_friction", seed=11)
    assert res.verdict == "explained"
    assert res.best.effects == ("coulomb_friction",)
    fitted = {(f.effects, tuple(f.forms.items())) for f in res.fits if len(f.effects) == 1}
    for e, effect in LIBRARY.items():
        assert ((e,), ()) in fitted
        for form in effect.forms:
            assert ((e,), ((e, form),)) in fitted
    path = "effects.coulomb_friction.F_c_N"
    assert res.best.values[path] == pytest.approx(case.truth[path], rel=TOLERANCE["coulomb_friction"])


# The other hidden effects compete with the library effects most like them (the bench runs every id
# against the whole library, two random cases each, at 10 s and 1 kHz).
RIVALS = {
    "bump_stop": ("gas_spring", "tire_damping", "damper_compliance"),
    "sensor_lag": ("damper_compliance", "speed_error", "tire_damping"),
    "wheel_lift": ("tire_enveloping", "tire_damping", "bump_stop"),
    "tire_damping": ("damper_compliance", "sensor_lag", "wheel_lift"),
    "tire_enveloping": ("wheel_lift", "sensor_lag", "frame_coupling"),
}


@pytest.mark.parametrize("effect", RIVALS)
def test_hidden_effect_is_named_and_its_parameter_recovered(effect):
    case, res, _ = _run(effect, seed=11, candidates=(effect, *RIVALS[effect]))
    assert res.verdict == "explained", [(f.effects, f.test_cost) for f in res.fits]
    best = res.best
    assert best.effects == (effect,)
    if effect == "tire_enveloping":  # the kernel's own ray tire: its other form, not the ring
        assert best.forms == {"tire_enveloping": "area"}
    if case.primary is not None:
        truth, got = case.truth[case.primary], best.values[case.primary]
        assert got == pytest.approx(truth, rel=TOLERANCE[effect]), (truth, got, best.std[case.primary])
        assert best.std[case.primary] > 0


@pytest.mark.parametrize("seed", [21])
def test_null_case_is_none(seed):
    _, res, _ = _run("none", seed)
    assert res.verdict == "none"
    assert res.best is None


def test_unlisted_obstacle_is_unexplained_and_located():
    case, res, pb = _run("unlisted_obstacle", seed=31, candidates=("tire_damping", "bump_stop", "sensor_lag"))
    assert res.verdict == "unexplained"
    assert res.best is None
    where = file_report(pb, res).where
    # the structure sits at the obstacle, or in the ringing just after it
    at = math.degrees(case.truth["obstacle_s0_m"] / case.run["drum"]["radius_m"])
    assert (where["drum_angle_deg"][0] - at) % 360.0 < 60.0


def test_drum_runout_is_found_by_the_data_driven_step():
    """Out of the library, but a drum-angle harmonic of order 1 is among the data terms: its amplitude
    is half the runout's peak-to-peak height (a cam one circumference long is h/2·(1 − cos θ)). The
    rivals are the three library effects that together once mimicked a runout's part at 40 km/h:
    the terms are proposed on the baseline too, not only on top of the best named model."""
    case, res, pb = _run("drum_runout", seed=31, candidates=("tire_damping", "coulomb_friction", "gas_spring"))
    top = res.ranked[0]
    assert "data:drum_order:1" in top.effects
    amp = math.hypot(top.values["effects.road_harmonics.c1_m"], top.values["effects.road_harmonics.s1_m"])
    assert amp == pytest.approx(case.truth["runout_m"] / 2, rel=0.15)
    rep = file_report(pb, res)
    assert rep.findings[0].effect.startswith("data:") or "data:drum_order:1" in rep.findings[0].effect


def test_free_parameter_of_the_run_file_is_fitted_in_the_baseline():
    """The run file marks the tire stiffness free and states it 30 % too high: the baseline fit
    recovers it, and what is left is noise (`none`), not an effect."""
    case = make_case("none", 41, duration_s=1.6, speed_kmh=35.0)
    true_k = case.run["rig"]["tire"]["k_N_per_m"]
    case.run["rig"]["tire"]["k_N_per_m"] = 1.3 * true_k
    case.run["free"] = ["rig.tire.k_N_per_m"]
    res = discover(make_problem(case.recording(), RunConfig.model_validate(case.run)))
    assert res.baseline_fit.values["rig.tire.k_N_per_m"] == pytest.approx(true_k, rel=0.05)
    assert res.verdict == "none"


def test_fit_never_sees_the_held_out_revolutions():
    """Corrupting only the held-out part changes the score, not the fitted parameter."""
    from discovery.fitting import fit

    case = make_case("coulomb_friction", 51, duration_s=1.6, speed_kmh=35.0)
    pb = make_problem(case.recording(), RunConfig.model_validate(case.run))
    obs = pb.observed()
    clean = fit(pb, ("coulomb_friction",), obs)
    pb.meas["travel"] = pb.meas["travel"] + 0.005 * pb.test
    dirty = fit(pb, ("coulomb_friction",), obs)
    path = "effects.coulomb_friction.F_c_N"
    assert dirty.values[path] == pytest.approx(clean.values[path], rel=1e-6)
    assert dirty.test_rmse["travel"] > 2 * clean.test_rmse["travel"]
