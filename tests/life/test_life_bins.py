"""Issue 26 item 5: bins that are what they say (edges, widths, counts), checked against numpy's own binning."""
from __future__ import annotations

import numpy as np
import pytest

from drive_sim.plant import quarter_car as qc
from life.mechanics import Mechanics
from life.settings import LifeSettings, LifeSettingsError, parse_settings
from life.steady import run_life
from life.tally import Tally, summarize
from networks.program_file import parse_program


def _widths_ok(edges: np.ndarray, lo: float, hi: float, width: float, n: int) -> None:
    assert edges.size == n + 1, f"{edges.size - 1} bins, expected {n}"
    np.testing.assert_allclose(np.diff(edges), width, rtol=0, atol=1e-12)
    assert edges[0] == pytest.approx(lo, abs=1e-12) and edges[-1] == pytest.approx(hi, abs=1e-12)


def test_the_default_travel_histogram_is_120_bins_of_1_mm(quarter_car):
    """What the planted bug (119 bins of 1.008 mm) broke, read from the report a user gets."""
    r = run_life(quarter_car, parse_program("name: p\nsteps:\n  - {speed_kmh: 25, rotations: 6}\n"))
    total = r.total.as_dict()
    _widths_ok(np.array(total["travel_histogram"]["edges_m"]), -0.06, 0.06, 0.001, 120)
    _widths_ok(np.array(total["velocity_histogram"]["edges_m_per_s"]), -3.0, 3.0, 0.05, 120)
    # every second of the test is in a bin or counted outside
    t = sum(total["travel_histogram"]["time_s"]) + total["travel_outside_histogram_s"]
    assert t == pytest.approx(total["duration_s"], rel=1e-9)


@pytest.mark.parametrize("bin_m,lo,hi,n", [(0.001, -0.06, 0.06, 120), (0.002, -0.05, 0.07, 60),
                                           (0.0005, -0.01, 0.04, 100)])
def test_each_sample_lands_in_the_bin_its_value_names(quarter_car, bin_m, lo, hi, n):
    """One revolution's samples binned independently: bin k holds the time with lo + k·w <= x < lo + (k+1)·w."""
    s = parse_settings(f"histograms: {{travel_bin_m: {bin_m}, travel_range_m: [{lo}, {hi}]}}\n", "life.yaml")
    mech = Mechanics(quarter_car, s)
    mech.ramp(mech.surface_speed(25.0))
    seg = mech.revolution()
    summary = summarize(seg, s)
    tally = Tally(s)
    _widths_ok(tally.travel_edges, lo, hi, bin_m, n)
    assert summary.travel_hist_s.size == n
    x, w = seg.rows[:, qc.O_TRAVEL], seg.weights_s
    k = np.floor((x - lo) / bin_m + 1e-9).astype(int)
    inside = (k >= 0) & (k < n)
    expected = np.bincount(k[inside], weights=w[inside], minlength=n)
    np.testing.assert_allclose(summary.travel_hist_s, expected, rtol=0, atol=1e-12)
    assert summary.travel_hist_s.sum() + summary.outside_s[0] == pytest.approx(w.sum(), rel=1e-12)


def test_a_range_that_is_no_whole_number_of_bins_is_refused():
    with pytest.raises(LifeSettingsError, match=r"life.yaml:1: histograms.*travel_range_m.*whole number"):
        parse_settings("histograms: {travel_bin_m: 0.001, travel_range_m: [-0.06, 0.0605]}\n", "life.yaml")
    assert LifeSettings().histograms.travel_bin_m == 0.001
