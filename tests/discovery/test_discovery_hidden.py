"""Hidden effects: the discovery must name the effect, recover its parameter, and say `none` / `unexplained`.

Each case is a short synthetic recording (1.6 s at 35 km/h: 4.7 drum revolutions),
random cams, sample rate, start time and noise (signal-to-noise 3..8). The full
randomised suite (10 s at 1 kHz, every speed) is `camdrum bench discovery`.
"""
from __future__ import annotations

import pytest

from drive_sim.discovery.discover import discover, make_problem
from drive_sim.discovery.effects import LIBRARY
from drive_sim.discovery.synthetic import make_case
from drive_sim.plant.config import RunConfig

# relative tolerance on the recovered primary parameter, per effect
TOLERANCE = {
    "frame_coupling": 0.1, "tire_damping": 0.2, "coulomb_friction": 0.15, "gas_spring": 0.2,
    "bump_stop": 0.35, "damper_compliance": 0.3, "temperature_fade": 0.2, "speed_error": 0.002,
    "sensor_lag": 0.2,
}


def _run(hidden: str, seed: int, **kw):
    case = make_case(hidden, seed, duration_s=kw.pop("duration_s", 1.6), speed_kmh=kw.pop("speed_kmh", 35.0), **kw)
    pb = make_problem(case.recording(), RunConfig.model_validate(case.run))
    return case, discover(pb)


@pytest.mark.parametrize("effect", list(LIBRARY))
def test_hidden_effect_is_named_and_its_parameter_recovered(effect):
    case, res = _run(effect, seed=11)
    assert res["verdict"] == "explained", [(f.effects, f.test_cost) for f in res["fits"]]
    best = res["best"]
    assert best.effects == (effect,)
    if case.primary is not None:
        truth, got = case.truth[case.primary], best.values[case.primary]
        assert got == pytest.approx(truth, rel=TOLERANCE[effect]), (truth, got, best.std[case.primary])
        assert best.std[case.primary] > 0


@pytest.mark.parametrize("seed", [21, 22])
def test_null_case_is_none(seed):
    _, res = _run("none", seed)
    assert res["verdict"] == "none"
    assert res["best"] is None


@pytest.mark.parametrize("cause", ["drum_runout", "unlisted_obstacle"])
def test_out_of_library_cause_is_unexplained(cause):
    _, res = _run(cause, seed=31)
    assert res["verdict"] == "unexplained"
    assert res["best"] is None
