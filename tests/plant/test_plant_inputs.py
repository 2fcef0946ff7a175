"""Measured inputs (base displacement, forces between the masses) and the data-driven kernel terms."""
from __future__ import annotations

import numpy as np
import pytest

from drive_sim.plant.config import RunConfig, parse_run
from drive_sim.plant.simulate import MeasuredInputs, simulate

RIG = {"type": "quarter_car", "m1_kg": 15.0, "m2_kg": 2.5, "spring": {"k_N_per_m": 30000.0},
       "damper": {"c_compression_Ns_per_m": 900.0, "c_rebound_Ns_per_m": 900.0},
       "tire": {"model": "point", "k_N_per_m": 120000.0, "c_Ns_per_m": 0.0, "radius_m": 0.3}}


def _inputs(fs=1000.0, dur=3.0, **cols):
    n = int(dur * fs)
    t = np.arange(n) / fs
    return t, MeasuredInputs(0.0, 1 / fs, {k: f(t) for k, f in cols.items()})


def test_run_file_with_base_and_forces_reads_as_the_spec_writes_it():
    run = parse_run("""
rig: {type: quarter_car, m1_kg: 15, m2_kg: 2.5, spring: {k_N_per_m: 30000},
      damper: {c_compression_Ns_per_m: 900, c_rebound_Ns_per_m: 1800},
      tire: {model: point, k_N_per_m: 120000, c_Ns_per_m: 60, radius_m: 0.36}}
base: {column: road_m}
forces: [{column: fc_cmd, gain_N: 1.0}]
free: [rig.spring.k_N_per_m, forces.0.gain_N]
""", "base.yaml")
    assert run.drum is None and run.base.column == "road_m" and run.forces[0].gain_N == 1.0


@pytest.mark.parametrize("text, field", [
    ("rig: {type: quarter_car, m1_kg: 15, m2_kg: 2.5, spring: {k_N_per_m: 1}, damper: {c_compression_Ns_per_m: 1, "
     "c_rebound_Ns_per_m: 1}, tire: {k_N_per_m: 1, c_Ns_per_m: 0, radius_m: 0.3}}\n", "drum"),
    ("rig: {type: quarter_car, m1_kg: 15, m2_kg: 2.5, spring: {k_N_per_m: 1}, damper: {c_compression_Ns_per_m: 1, "
     "c_rebound_Ns_per_m: 1}, tire: {k_N_per_m: 1, c_Ns_per_m: 0, radius_m: 0.3}}\nbase: {column: r}\n"
     "cams: [{height_m: 0.01, length_m: 0.1, s0_m: 0}]\n", "cams"),
])
def test_a_run_needs_a_drum_or_a_base_not_both(text, field):
    with pytest.raises(ValueError) as e:
        parse_run(text, "bad.yaml")
    assert "bad.yaml" in str(e.value) and field in str(e.value)


def test_a_slow_base_motion_is_followed_by_both_masses():
    """Far below the rig's modes the whole rig rides on the base: x1 ≈ x2 ≈ road, travel ≈ 0."""
    run = RunConfig.model_validate({"rig": RIG, "base": {"column": "road_m"}})
    t, inp = _inputs(road_m=lambda t: 0.01 * np.sin(2 * np.pi * 0.3 * t))
    res = simulate(run, 3.0, inputs=inp, output_rate_hz=1000.0)
    road = 0.01 * np.sin(2 * np.pi * 0.3 * res.t)
    assert np.max(np.abs(res.sprung - road)) < 5e-4
    assert np.max(np.abs(res.travel)) < 5e-4


def test_a_force_between_the_masses_lifts_the_sprung_mass_by_f_over_k():
    run = RunConfig.model_validate({"rig": RIG, "base": {"column": "road_m"},
                                    "forces": [{"column": "fc", "gain_N": 2.0}]})
    t, inp = _inputs(road_m=lambda t: 0 * t, fc=lambda t: np.where(t > 0.5, 150.0, 0.0))
    res = simulate(run, 3.0, inputs=inp, output_rate_hz=1000.0)
    # 300 N pushes the masses apart: the spring extends by F/k1 (travel −F/k1); an internal force
    # leaves the tire's load, so the wheel stays where it was
    assert res.travel[-1] == pytest.approx(-300.0 / 30000.0, rel=0.02)
    assert res.sprung[-1] == pytest.approx(300.0 / 30000.0, rel=0.02)
    assert abs(res.unsprung[-1]) < 1e-6


def test_missing_input_column_is_named():
    run = RunConfig.model_validate({"rig": RIG, "base": {"column": "road_m"}})
    _, inp = _inputs(other=lambda t: t)
    with pytest.raises(ValueError, match="road_m"):
        simulate(run, 1.0, inputs=inp)


def test_data_term_x_is_an_extra_stiffness():
    bump = {"drum": {"speed_kmh": 20.0}, "cams": [{"height_m": 0.03, "length_m": 0.2, "s0_m": 1.0}]}
    stiffer = RunConfig.model_validate({"rig": {**RIG, "spring": {"k_N_per_m": 35000.0}}, **bump})
    with_term = RunConfig.model_validate({"rig": RIG, **bump,
                                          "effects": {"data_terms": {"terms": {"x": 5000.0}}}})
    a, b = simulate(stiffer, 1.5), simulate(with_term, 1.5)
    np.testing.assert_allclose(a.travel, b.travel, atol=1e-9)


def test_an_order_one_road_harmonic_is_an_eccentric_drum():
    """c1·cos θ on a flat drum moves the wheel once per revolution by about c1 at low speed."""
    run = RunConfig.model_validate({"rig": RIG, "drum": {"speed_kmh": 3.0},
                                    "effects": {"road_harmonics": {"c1_m": 0.002}}})
    res = simulate(run, 6.0, output_rate_hz=500.0)
    last = res.t > 2.0
    assert np.ptp(res.unsprung[last]) == pytest.approx(0.004, rel=0.05)
    with pytest.raises(ValueError, match="unknown data terms"):
        RunConfig.model_validate({"rig": RIG, "drum": {"speed_kmh": 3.0},
                                  "effects": {"data_terms": {"terms": {"x^9": 1.0}}}})
