"""simulate(): streamed output equals the in-memory run; chunking and output rate."""
from __future__ import annotations

import sys

import numpy as np
import pytest

from drive_sim.plant import simulate
from drive_sim.plant.simulate import COLUMNS


def test_streamed_csv_equals_in_memory(qc_run, tmp_path, monkeypatch):
    sim = sys.modules["drive_sim.plant.simulate"]  # the module; the package exports the function
    monkeypatch.setattr(sim, "CHUNK_STEPS", 3000)  # several chunks, state carried across them
    kept = simulate(qc_run, 1.0, effects={"sensor_lag": {"tau_s": 0.005}})
    path = tmp_path / "run.csv"
    streamed = simulate(qc_run, 1.0, effects={"sensor_lag": {"tau_s": 0.005}}, out=path)
    assert streamed.t.size == 0 and streamed.path == path
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    assert data.shape == (kept.t.size, len(COLUMNS))
    np.testing.assert_allclose(data[:, COLUMNS.index("travel_m")], kept.travel, rtol=1e-7, atol=1e-12)
    np.testing.assert_allclose(data[:, COLUMNS.index("tire_force_N")], kept.tire_force, rtol=1e-7,
                               atol=1e-9)
    assert streamed.summary.as_dict() == pytest.approx(kept.summary.as_dict())


def test_output_rate_decimates_the_same_trajectory(qc_run):
    full = simulate(qc_run, 0.5)
    sparse = simulate(qc_run, 0.5, output_rate_hz=500)
    assert sparse.t.size == 250
    np.testing.assert_allclose(np.diff(sparse.t), 0.002)
    np.testing.assert_array_equal(sparse.travel, full.travel[::20])


def test_start_angle_shifts_the_road(one_bump_run):
    r = one_bump_run.drum.radius_m
    res = simulate(one_bump_run, 0.2, start_angle=1.0 / r)  # 1 m of arc on
    t_bump = res.t[np.argmax(res.road > 0)]
    np.testing.assert_allclose(t_bump, 0.2 / (12 / 3.6), atol=2e-4)
    np.testing.assert_allclose(res.drum_angle[0], 1.0 / r)


def test_bad_arguments_are_refused(qc_run):
    with pytest.raises(ValueError):
        simulate(qc_run, 0.0)
    with pytest.raises(ValueError):
        simulate(qc_run, 1.0, dt_s=1e-12)


def test_parquet_streams_when_pyarrow_is_there_else_says_so(qc_run, tmp_path):
    try:
        import pyarrow.parquet as pq
    except ImportError:
        with pytest.raises(ValueError, match="pyarrow"):
            simulate(qc_run, 0.1, out=tmp_path / "run.parquet")
        return
    simulate(qc_run, 0.1, out=tmp_path / "run.parquet")
    assert pq.read_table(tmp_path / "run.parquet").num_rows == 1000
