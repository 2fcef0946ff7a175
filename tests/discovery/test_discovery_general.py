"""Discovery beyond its own kernel: base-excited runs, partial findings, the independent truth model,
sparse regression, and dyno files that are not periodic or come with a sidecar of conditions."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from discovery import dyno
from discovery.cli import main
from discovery.discover import discover
from discovery.io import read_recording
from discovery.problem import make_problem
from discovery.sparse import select
from drive_sim.plant.config import RunConfig
from drive_sim.plant.simulate import MeasuredInputs, simulate

RIG = {"type": "quarter_car", "m1_kg": 15.0, "m2_kg": 2.5, "spring": {"k_N_per_m": 30000.0},
       "damper": {"c_compression_Ns_per_m": 900.0, "c_rebound_Ns_per_m": 1800.0},
       "tire": {"model": "point", "k_N_per_m": 120000.0, "c_Ns_per_m": 60.0, "radius_m": 0.36}}


def test_stlsq_keeps_the_true_terms_and_drops_one_that_only_fits_the_training_rows():
    rng = np.random.default_rng(3)
    X = rng.normal(size=(3000, 6))
    y = 2.0 * X[:, 1] - 0.7 * X[:, 4] + 0.05 * rng.normal(size=3000)
    train = np.arange(3000) < 1500
    X[train, 5] = y[train] - (2.0 * X[train, 1] - 0.7 * X[train, 4])  # a column that is noise held out
    fit = select(X, y, train, ~train)
    assert fit.support == (1, 4)
    np.testing.assert_allclose(fit.coef[[1, 4]], [2.0, -0.7], atol=0.02)


def _base_recording(tmp_path, friction_N: float, gain: float, seed: int = 0):
    """A shaker run of the plant: white-noise road, an actuator force command, hidden friction."""
    rng = np.random.default_rng(seed)
    fs, dur = 400.0, 4.0
    n = int(fs * dur)
    t = np.arange(n) / fs
    from scipy.signal import butter, sosfiltfilt
    road = sosfiltfilt(butter(4, 8.0, fs=fs, output="sos"), rng.normal(0, 0.02, n))
    cmd = sosfiltfilt(butter(4, 3.0, fs=fs, output="sos"), rng.normal(0, 80.0, n))
    truth = RunConfig.model_validate({"rig": RIG, "base": {"column": "road_m"},
                                      "forces": [{"column": "fc_cmd", "gain_N": gain}],
                                      "effects": {"coulomb_friction": {"F_c_N": friction_N}}})
    res = simulate(truth, dur + 1.1, inputs=MeasuredInputs(1.0, 1 / fs, {"road_m": road, "fc_cmd": cmd}),
                   output_rate_hz=fs)
    sel = res.t >= 1.0 - 1e-9
    travel = res.travel[sel][:n]
    travel = travel - travel[0] + rng.normal(0, 2e-5, n)
    lines = ["time_s,travel_m,road_m,fc_cmd,coil_temp_C"]
    lines += [f"{a:.5f},{b:.7g},{c:.7g},{d:.6g},{25 + 0.1 * math.sin(a):.4f}"
              for a, b, c, d in zip(t, travel, road, cmd)]
    p = tmp_path / "shaker.csv"
    p.write_text("\n".join(lines) + "\n")
    return p


def test_base_excited_run_with_a_free_force_gain_names_the_friction(tmp_path):
    """The road is measured, the actuator gain is free and stated 40 % low. Friction and a low gain both
    shrink the response, so the baseline's gain is off; with the friction named, both come back."""
    p = _base_recording(tmp_path, friction_N=25.0, gain=1.5)
    run = RunConfig.model_validate({"rig": RIG, "base": {"column": "road_m"},
                                    "forces": [{"column": "fc_cmd", "gain_N": 0.9}], "free": ["forces.0.gain_N"]})
    pb = make_problem(read_recording(p, kind="run"), run)
    assert pb.period_s is None and pb.train.any() and pb.test.any() and not (pb.train & pb.test).any()
    res = discover(pb, candidates=["coulomb_friction", "gas_spring", "sensor_lag"])
    top = res.ranked[0]
    assert top.effects[0] == "coulomb_friction"
    assert top.values["forces.0.gain_N"] == pytest.approx(1.5, rel=0.15)
    assert top.values["effects.coulomb_friction.F_c_N"] == pytest.approx(25.0, rel=0.3)
    # the unused temperature column was checked against the residual
    assert "coil_temp_C" in res.channels.checked


def test_base_run_naming_a_missing_column_exits_2(tmp_path, capsys):
    p = tmp_path / "r.csv"
    p.write_text("time_s,travel_m,road_m\n" + "".join(f"{i / 500:.4f},0.0{i % 7},0.001\n" for i in range(300)))
    run = tmp_path / "run.yaml"
    run.write_text("rig: " + json.dumps(RIG) + "\nbase: {column: road_m}\nforces: [{column: fc_cmd}]\n")
    assert main([str(p), "--run", str(run), "--json", str(tmp_path / "o.json")]) == 2
    err = capsys.readouterr().err
    assert "r.csv" in err and "fc_cmd" in err and "Traceback" not in err


def _white_noise_dyno(path, seed=0, fs=400.0, dur=3.0, with_voltage=True):
    """An MR-like damper under white-noise stroke: force = c·v + (F0 + F1·V)·sign(v), V switching 0/2 V."""
    rng = np.random.default_rng(seed)
    n = int(fs * dur)
    t = np.arange(n) / fs
    from scipy.signal import butter, sosfiltfilt
    x = sosfiltfilt(butter(4, 6.0, fs=fs, output="sos"), rng.normal(0, 0.02, n))
    v = np.gradient(x, t)
    volt = np.where(np.sin(2 * np.pi * 0.7 * t + 0.3) > 0, 2.0, 0.0)
    f = 800 * v + (30 + 120 * volt) * np.tanh(v / 0.002) + rng.normal(0, 3.0, n)
    cols = "time_s,Displacement (mm),Force (N)" + (",coil_V" if with_voltage else "")
    rows = [f"{a:.4f},{1e3 * b:.5f},{c:.3f}" + (f",{d:.2f}" if with_voltage else "") for a, b, c, d in zip(t, x, f, volt)]
    path.write_text(cols + "\n" + "\n".join(rows) + "\n")
    return path


def test_white_noise_dyno_is_held_out_in_blocks_of_time_and_the_voltage_is_named(tmp_path):
    p = _white_noise_dyno(tmp_path / "mr.csv")
    d = dyno.prepare(read_recording(p))
    assert not d.periodic and np.unique(d.cycle).size == dyno.TIME_BLOCKS
    res = dyno.analyse([p], candidates=("coulomb_friction", "damper_compliance"))
    assert res.held_out["mr.csv"].startswith("blocks of time")
    assert res.channels.strongest == "coil_V"
    assert res.channels.strongest_gain > 0.5
    assert any(f.effect.count("channel:coil_V") == 1 for f in res.findings)


def test_sidecar_conditions_set_the_setting_and_gas_pressure(tmp_path):
    p = _white_noise_dyno(tmp_path / "a.csv", dur=2.0, with_voltage=False)
    (tmp_path / "conditions.yaml").write_text("files:\n  a.csv: {setting: valve_3, gas_pressure_psi: 100, oil_C: 40}\n")
    from discovery.conditions import find_sidecar
    sidecar, where = find_sidecar([p])
    rec = read_recording(p, sidecar=sidecar)
    assert where.endswith("conditions.yaml")
    assert rec.conditions["setting"] == "valve_3" and rec.conditions["oil_C"] == 40.0
    assert rec.conditions["gas_pressure_Pa"] == pytest.approx(689475.7, rel=1e-6)


def test_bad_sidecar_exits_2_naming_the_line(tmp_path, capsys):
    p = _white_noise_dyno(tmp_path / "a.csv", dur=2.0, with_voltage=False)
    (tmp_path / "conditions.yaml").write_text("files:\n  a.csv:\n    setting: x\n    oil_C: warm\n")
    assert main([str(p), "--json", str(tmp_path / "o.json")]) == 2
    err = capsys.readouterr().err
    assert "conditions.yaml:2" in err and "oil_C" in err and "must be a number" in err


@pytest.mark.parametrize("rows, words", [
    (40, "samples"),
    (0, "constant"),
])
def test_short_or_still_dyno_file_exits_2_with_the_reason(tmp_path, capsys, rows, words):
    n = rows or 500
    x = "0.0" if rows == 0 else None
    lines = [f"{i / 500:.4f},{x or f'{math.sin(i / 10):.4f}'},{math.cos(i / 10):.3f}" for i in range(n)]
    p = tmp_path / "one.csv"
    p.write_text("time_s,Displacement (mm),Force (N)\n" + "\n".join(lines) + "\n")
    assert main([str(p), "--json", str(tmp_path / "o.json")]) == 2
    err = capsys.readouterr().err
    assert "one.csv" in err and words in err and "Traceback" not in err and "numpy" not in err


def _independent(name: str, candidates: tuple[str, ...]):
    from discovery.truth.suite import SPECS, independent_suite, make_independent

    spec, seed = next((s, n) for s, n in independent_suite() if s.name == name)
    assert spec in SPECS
    case = make_independent(spec, seed)
    res = discover(make_problem(case.recording(), RunConfig.model_validate(case.run)), candidates=candidates)
    top = res.ranked[0] if res.ranked else None
    return case, res, top


def test_independent_truth_ring_enveloping_is_named_tire_enveloping():
    """The thesis's central effect in another form than any candidate's: the independent simulator
    (solve_ivp) puts a point tire under a rigid ring of its own radius. The candidate is a generic
    road filter, not that ring: it must still be the one named, and leave noise."""
    case, res, top = _independent("ring enveloping", ("tire_enveloping", "sensor_lag", "tire_damping",
                                                      "damper_compliance"))
    assert case.correct(res.verdict, top.effects), [(f.name, f.test_cost) for f in res.ranked]
    assert top.effects == ("tire_enveloping",) and res.verdict == "explained"
    assert top.forms == {}  # the ring form, not the ray tire
    # the ring's radius is not the candidate's (a footprint takes part of it), but of its order
    assert 0.3 * case.truth["hidden"]["ring_enveloping"]["radius_m"] < \
        top.values["effects.tire_enveloping.ring_radius_m"] < 3 * case.truth["hidden"]["ring_enveloping"]["radius_m"]


def test_independent_truth_two_hidden_effects_are_both_named():
    """Stribeck friction beside a polytropic air spring: the air spring alone already leaves only a
    little, but what it leaves is friction, and the held-out test on the remainder names it too."""
    case, res, top = _independent("friction + air spring", ("gas_spring", "coulomb_friction", "bump_stop",
                                                            "damper_compliance"))
    assert set(top.effects) == {"gas_spring", "coulomb_friction"}, [(f.name, f.test_cost) for f in res.ranked]
    assert case.correct(res.verdict, top.effects)
    single = next(f for f in res.fits if f.effects == ("gas_spring",))
    assert top.test_cost < single.test_cost
