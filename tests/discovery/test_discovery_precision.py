"""Every cause named earns its place (issue #21): a candidate joins a combination only on held-out
evidence beyond noise and beyond what the others already explain; a re-fit of a nominal parameter
is not a cause unless it changes the answer; each finding carries its confidence. And the second
truth model, written apart from the first and from the plant, agrees with the plant where nothing
is hidden (its null cases are the peer check of the rigs' kinematics and tire)."""
from __future__ import annotations

import dataclasses

import pytest

from discovery.discover import NOMINAL, discover
from discovery.fitting import fit, noise_level
from discovery.metrics import structure
from discovery.problem import make_problem
from discovery.report import file_report
from discovery.synthetic import make_case
from discovery.truth.second_suite import SECOND_SPECS, make_second
from drive_sim.plant.config import RunConfig


def _spec(name: str, **changes):
    spec = next(s for s in SECOND_SPECS if s.name == name)
    return dataclasses.replace(spec, **changes)


@pytest.mark.parametrize("name", ["nothing hidden", "nothing hidden, fork"])
def test_second_truth_with_nothing_hidden_is_the_plant_to_noise_level(name):
    """Another integrator (fixed-step RK4 in other coordinates, hand-written fork Jacobian, cubic road)
    on the same run file: the plant's baseline leaves no structure."""
    case = make_second(_spec(name, revolutions=2.5, rate_hz=200.0), 7001)
    pb = make_problem(case.recording(), RunConfig.model_validate(case.run))
    base = fit(pb, (), pb.observed())
    sigma = noise_level(pb, base.evaluation, pb.test)
    assert structure(base.test_cost, sigma) < 0.5 * sigma


def test_a_nominal_refit_riding_along_is_not_named():
    """Friction hidden; the tire's damping is a nominal parameter the run file states: the pair is
    tried, its evidence recorded, and it is not accepted because it does not change the answer."""
    case = make_case("coulomb_friction", 11, duration_s=1.6, speed_kmh=35.0)
    res = discover(make_problem(case.recording(), RunConfig.model_validate(case.run)),
                   candidates=("coulomb_friction", "tire_damping", "gas_spring"), extend_model=False)
    assert res.verdict == "explained"
    assert res.ranked[0].effects == ("coulomb_friction",)
    assert all(set(f.effects) == {"coulomb_friction"} or len(f.effects) == 1 for f in res.ranked)
    pair = [t for t in res.tests if "tire_damping" in t["model"] and "coulomb_friction" in t["model"]]
    assert pair and not any(t["accepted"] for t in pair)
    assert "tire_damping" in NOMINAL


def test_second_truth_single_effect_is_named_alone_with_its_confidence():
    """An isothermal air spring (a form neither the library nor the first truth chose) among its
    rivals: gas_spring named alone, its finding's confidence and the model it was compared with given."""
    case = make_second(_spec("isothermal air spring", revolutions=3.0, rate_hz=500.0), 6006)
    pb = make_problem(case.recording(), RunConfig.model_validate(case.run))
    res = discover(pb, candidates=("gas_spring", "bump_stop", "tire_damping", "damper_compliance"),
                   extend_model=False)
    assert res.ranked[0].effects == ("gas_spring",)
    top = file_report(pb, res).findings[0]
    assert top.evidence["compared_with"] == "baseline"
    assert 0.9 <= top.evidence["confidence"] <= 1.0
    assert top.evidence["z"] > 4.0


def test_a_fit_that_ends_above_the_baseline_cost_is_started_again():
    """A bump stop started beyond the largest travel never touches: no gradient, the fit ends where it
    started, at the baseline's cost. Asked to do better than that (a floor below it), it is started
    again from other points of its range and keeps the lowest fitted-sample cost."""
    case = make_case("bump_stop", 13, duration_s=1.6, speed_kmh=35.0)
    pb = make_problem(case.recording(), RunConfig.model_validate(case.run))
    obs = pb.observed()
    stuck = {"effects.bump_stop.x0_m": 1.0}  # clipped to the top of its range: above every travel
    base = fit(pb, (), obs)
    once = fit(pb, ("bump_stop",), obs, start=stuck)
    assert once.train_cost >= 0.99 * base.train_cost
    again = fit(pb, ("bump_stop",), obs, start=stuck, floor=0.5 * base.train_cost)
    assert again.train_cost < 0.5 * once.train_cost
