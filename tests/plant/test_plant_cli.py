"""`camdrum simulate` and `camdrum bench plant`."""
from __future__ import annotations

import json

from drive_sim.plant import bench, cli
from tests.plant.conftest import EXAMPLES


def test_simulate_writes_series_plots_and_summary(tmp_path, capsys):
    rc = cli.main([str(EXAMPLES / "quarter_car.yaml"), "--duration", "0.6", "--out", str(tmp_path), "--json"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["peak_compression_m"] > 0.01 and summary["energy_dissipated_J"] > 0
    assert (tmp_path / "quarter_car.csv").stat().st_size > 0
    for name in cli.PLOTS:
        assert (tmp_path / f"quarter_car_{name}.png").read_bytes()[:4] == b"\x89PNG"
    rows = (tmp_path / "quarter_car.csv").read_text().splitlines()
    assert len(rows) == 1 + 300  # 0.6 s at the run's 500 Hz sensor rate


def test_simulate_writes_under_camdrum_out_by_default(tmp_path, monkeypatch):
    """Issue 27 item 6: nothing lands in the working folder itself."""
    monkeypatch.chdir(tmp_path)
    assert cli.main([str(EXAMPLES / "quarter_car.yaml"), "--duration", "0.1", "--no-plots"]) == 0
    assert (tmp_path / "camdrum-out" / "sim_quarter_car" / "quarter_car.csv").stat().st_size > 0
    assert [p.name for p in tmp_path.iterdir()] == ["camdrum-out"]


def test_simulate_reports_a_bad_run_file(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text((EXAMPLES / "quarter_car.yaml").read_text().replace("m1_kg: 15.0", "m1_kg: -15.0"))
    assert cli.main([str(bad), "--out", str(tmp_path)]) == 2
    assert f"{bad}:3: rig.m1_kg" in capsys.readouterr().err


def test_butterworth_velocity_recovers_a_slow_sine():
    import numpy as np

    t = np.arange(0, 2, 0.002)
    v = cli.butterworth_velocity(t, 0.01 * np.sin(2 * np.pi * t), cutoff_hz=20)
    np.testing.assert_allclose(v[100:-100], 0.02 * np.pi * np.cos(2 * np.pi * t[100:-100]), atol=1e-4)


def test_bench_prints_its_figures(capsys):
    assert bench.main(["--json", "--seconds", "0.5"]) == 0
    figures = json.loads(capsys.readouterr().out)
    for key in ("point_steps_per_s", "area180_steps_per_s", "point_realtime_factor", "area180_realtime_factor"):
        assert figures[key] > 0
