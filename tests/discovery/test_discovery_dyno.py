"""The damper-dyno analysis: a hidden lag and gas force are recovered; the real recordings show a lag."""
from __future__ import annotations

from datetime import datetime, timedelta

import numpy as np
import pytest

from discovery import dyno
from discovery.io import read_recording


def _table_force(v):
    """A plausible digressive damper curve [N] at v [m/s], stiffer in rebound (v < 0)."""
    return np.where(v > 0, 1500 * np.tanh(v / 0.1) * 0.2, 2500 * np.tanh(v / 0.1) * 0.2) + 300 * v


def _write_dyno(path, *, tau=0.0, a_gas=0.0, psi=100.0, speed_in_s=5.0, cycles=8, rate=300.0, seed=0, flip=False):
    rng = np.random.default_rng(seed)
    r = 0.01905  # crank radius [m]
    w = speed_in_s * 0.0254 / r
    t = np.arange(0, 2 * np.pi * cycles / w, 1 / rate)
    x = 0.031 + r * np.sin(w * t)
    v = r * w * np.cos(w * t)
    f = _table_force(v)
    if tau > 0:  # first-order lag, exact discretisation
        a = np.exp(-1 / rate / tau)
        out = np.empty_like(f)
        acc = f[0]
        for i, fi in enumerate(f):
            acc = a * acc + (1 - a) * fi
            out[i] = acc
        f = out
    f = f + a_gas * psi * 6894.757 + rng.normal(0, 2.0, t.size)
    if flip:
        f = -f
    t0 = datetime(2025, 11, 14, 19, 15, 18)
    lines = ["Timestamp,Force (N),Displacement (mm),Temperature (C)"]
    for ti, fi, xi in zip(t, f, x):
        lines.append(f"{(t0 + timedelta(seconds=float(ti))).isoformat(sep=' ')},{fi:.4f},{1e3 * xi:.4f},25.0")
    path.write_text("\n".join(lines) + "\n")
    return path


def test_lag_recovered_from_a_synthetic_dyno(tmp_path):
    p = _write_dyno(tmp_path / "t1_1_1_1_1_s5_n8_100psi.csv", tau=0.015)
    d = dyno.prepare(read_recording(p))
    m = dyno.DamperModel(("damper_compliance",), dyno.knots_for([d])).fit([d])
    # a constant lag was hidden: the high-speed lag carries it, the extra lag at reversal stays small
    tau, std = m.parameters()["tau_s"]
    assert tau == pytest.approx(0.015, rel=0.15)
    assert 0 < std < 0.005
    assert m.parameters()["tau_rev_s"][0] < 0.005
    base = dyno.DamperModel((), dyno.knots_for([d])).fit([d])
    r_base = np.sqrt(np.mean((d.force - base.predict(d)) ** 2))
    r_lag = np.sqrt(np.mean((d.force - m.predict(d)) ** 2))
    assert r_lag < 0.5 * r_base


def test_polarity_is_normalised(tmp_path):
    p = _write_dyno(tmp_path / "t1_1_1_1_1_s5_n8_100psi.csv", flip=True)
    d = dyno.prepare(read_recording(p))
    assert d.flipped and np.mean(d.force * d.v) > 0


def test_gas_force_found_across_files_held_out(tmp_path):
    """Three files of one valving at 50/100/150 psi: the table cannot carry the pressure's offset."""
    paths = [_write_dyno(tmp_path / f"t1_2_2_9_9_s5_n6_{psi}psi.csv", a_gas=6e-5, psi=psi, cycles=6, seed=i)
             for i, psi in enumerate((50, 100, 150))]
    res = dyno.analyse(paths)
    best = res.findings[0]
    assert "gas_spring" in best.effects
    assert best.parameters["A_gas_m2@2_2_9_9"] == pytest.approx(6e-5, rel=0.1)
    assert best.gain > 0.5
    assert res.verdict == "explained"  # the hidden gas force is all there was: noise is left
    # no lag was hidden: the lag-only candidate must not beat the gas force
    lag = next(c for c in res.candidates if c["effects"] == ["damper_compliance"])
    gas = next(c for c in res.candidates if c["effects"] == ["gas_spring"])
    assert gas["heldout_rmse"] < lag["heldout_rmse"]


def test_real_dyno_recordings_show_a_force_lag(dyno_dir):
    """On real files (one valving, three speeds/pressures, whole files held out) the velocity-only
    table leaves a lag of force behind velocity; adding one cuts the held-out error."""
    names = ["t1_1_1_18_18_s5_n10_150psi.csv", "t1_1_1_18_18_s5_n10_50psi.csv", "t1_1_1_18_18_s6_n10_100psi.csv"]
    paths = [dyno_dir / n for n in names]
    if not all(p.exists() for p in paths):
        pytest.skip(f"expected dyno files {names} in {dyno_dir}")
    res = dyno.analyse(paths)
    best = res.findings[0]
    assert {"damper_compliance", "sensor_lag"} & set(best.effects)
    assert best.gain > 0.3
    lag = best.parameters.get("tau_s@1_1_18_18", best.parameters.get("delay_s@1_1_18_18"))
    assert 0.005 < lag < 0.06
    assert res.verdict in ("explained", "unexplained")  # the table alone is not at noise level
