"""Files as people have them: a 7-cycle friction-damper file whose run-up and stop take two cycles
each is held out on alternate cycles (it was refused: "too short to hold anything out")."""
from __future__ import annotations

import json

import numpy as np

from discovery.cli import main


def test_a_seven_cycle_file_with_long_ramps_is_held_out_on_alternate_cycles(tmp_path):
    fs, f_hz, n_cycles, ramp_s = 1024, 1.0, 7, 2.0
    t = np.arange(int(n_cycles / f_hz * fs)) / fs
    env = np.clip(np.minimum(t / ramp_s, (t[-1] - t) / ramp_s), 0.0, 1.0)
    x = 0.0127 * env * np.sin(2 * np.pi * f_hz * t)
    v = np.gradient(x, t)
    # a friction damper: the force lags the stroke at reversal (a series compliance), plus noise
    force = 2000.0 * np.tanh(v / 0.005) + 3000.0 * v + np.random.default_rng(0).normal(0.0, 20.0, t.size)
    p = tmp_path / "fd7.csv"
    p.write_text("time_s,Displacement (m),Force (N)\n"
                 + "".join(f"{a:.6f},{b:.6g},{c:.6g}\n" for a, b, c in zip(t, x, force)))
    out = tmp_path / "r.json"
    assert main([str(p), "--json", str(out)]) == 0
    rep = json.loads(out.read_text())
    assert rep["held_out"]["fd7.csv"] == "whole cycles: alternate cycles fitted and scored"
    assert np.isfinite(rep["baseline"]["rmse"])
    assert rep["baseline"]["rmse"] < 100.0  # the table of velocity predicts the held-out cycles
