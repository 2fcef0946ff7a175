"""Recordings with columns the run file does not name: used where they explain something,
reported otherwise, never a crash (issue #21: every drum run with an extra column crashed in the
data-driven step, which drove the run by a column without passing the measured inputs)."""
from __future__ import annotations

import math

import numpy as np

from discovery.discover import discover
from discovery.problem import make_problem
from discovery.synthetic import make_case
from drive_sim.plant.config import RunConfig
from drive_sim.plant.simulate import MeasuredInputs, simulate


def test_a_decoy_column_on_a_drum_run_is_checked_and_reported_not_named():
    case = make_case("coulomb_friction", 11, duration_s=1.6, speed_kmh=35.0)
    rec = case.recording()
    rng = np.random.default_rng(4)
    rec.extra["decoy_V"] = rng.normal(0.0, 1.0, rec.t.size)
    rec.extra["room_temp_C"] = 22.0 + 0.01 * np.arange(rec.t.size)
    res = discover(make_problem(rec, RunConfig.model_validate(case.run)),
                   candidates=("coulomb_friction", "tire_damping"))
    assert res.verdict == "explained"
    assert res.ranked[0].effects == ("coulomb_friction",)
    assert not any(e.startswith("channel:") for f in res.ranked for e in f.effects)
    assert set(res.channels.checked) == {"decoy_V", "room_temp_C"}
    assert res.channels.checked["decoy_V"].heldout_gain < 0.05


def test_an_unlisted_force_column_on_a_drum_run_is_named_as_the_channel():
    """A shaker force acts on the drum run's masses but the run file does not list it: the
    recording's column explains the residual, and the finding names it."""
    case = make_case("none", 12, duration_s=1.6, speed_kmh=35.0, rate_hz=500.0)
    rng = np.random.default_rng(5)
    n = case.t.size
    t = np.arange(n) / case.rate_hz
    force = 40.0 * np.sin(2 * math.pi * 7.3 * t) + 15.0 * np.sin(2 * math.pi * 2.1 * t + 1.0)
    truth = RunConfig.model_validate({**case.run, "forces": [{"column": "shaker_N", "gain_N": 1.0}]})
    sim = simulate(truth, case.start_s + t[-1] + 0.1,
                   inputs=MeasuredInputs(case.start_s, 1.0 / case.rate_hz, {"shaker_N": force}))
    travel = np.interp(case.start_s + t, sim.t, sim.travel) + rng.normal(0.0, 2e-4, n)
    rec = case.recording()
    rec.channels = {"travel": travel}
    rec.extra["shaker_N"] = force
    rec.extra["decoy_V"] = rng.normal(0.0, 1.0, n)
    res = discover(make_problem(rec, RunConfig.model_validate(case.run)), candidates=("tire_damping",))
    assert res.verdict != "none"
    top = res.ranked[0]
    assert "channel:shaker_N" in top.effects
    assert "channel:decoy_V" not in top.effects
    gain = next(v for k, v in top.values.items() if k.endswith("gain_N"))
    assert math.isclose(gain, 1.0, rel_tol=0.15)
