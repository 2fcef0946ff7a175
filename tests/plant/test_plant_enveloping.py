"""The effective road of a ring tire: a rigid ring over the cams, averaged over a footprint."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from drive_sim.plant import simulate
from drive_sim.plant.road import effective_road, ring_dilation, road_profile

CIRC = 2 * math.pi * 0.5305
CAM = np.array([[1.20, 0.20, 0.05]])  # s0, length, height: the 50 mm cam


def test_without_ring_or_footprint_the_table_is_the_cams():
    table = effective_road(CAM, CIRC, 0.0, 0.0)
    s = np.arange(table.shape[0]) * CIRC / table.shape[0]
    np.testing.assert_allclose(table[:, 0], road_profile(s, CAM, CIRC), atol=1e-12)


def test_a_ring_rises_before_the_cam_by_the_circle_it_rests_on():
    """A 0.3 m ring first touches a 50 mm cosine cam where its circle meets the cam's flank; it is
    lifted the whole cam height at the top (the cam's top is sharper than the ring)."""
    ring = 0.3
    table = effective_road(CAM, CIRC, ring, 0.0)
    s = np.arange(table.shape[0]) * CIRC / table.shape[0]
    w = table[:, 0]
    assert w.max() == pytest.approx(0.05, rel=1e-3)
    assert s[np.argmax(w)] == pytest.approx(1.30, abs=2e-3)
    lifted = s[w > 1e-4]
    assert lifted.min() < 1.20 - 0.05  # the ring is up while the cam is still ahead of its centre
    # by hand: resting on the cam's top point alone, the ring is lifted h − (R − √(R² − x²)) at x from it
    x = 0.1
    i = int(round((1.30 - x) / (CIRC / s.size)))
    assert w[i] >= 0.05 - (ring - math.sqrt(ring**2 - x**2)) - 1e-4


@settings(max_examples=25, deadline=None)
@given(radius=st.floats(0.0, 0.6), footprint=st.floats(0.0, 0.3),
       h=st.floats(0.005, 0.06), length=st.floats(0.05, 0.4))
def test_ring_is_never_below_the_road_and_the_footprint_keeps_the_mean(radius, footprint, h, length):
    cams = np.array([[0.5, length, h]])
    n = 3333
    ds = CIRC / n
    w = road_profile(np.arange(n) * ds, cams, CIRC)
    lifted = ring_dilation(w, ds, radius)
    assert np.all(lifted >= w - 1e-12)
    assert lifted.max() == pytest.approx(w.max(), abs=1e-9)  # a ring never climbs above the top
    table = effective_road(cams, CIRC, radius, footprint)
    # the footprint averages: the mean height over the drum is the ring's
    assert table[:, 0].mean() == pytest.approx(ring_dilation(road_profile(
        np.arange(table.shape[0]) * CIRC / table.shape[0], cams, CIRC), CIRC / table.shape[0], radius).mean(),
        rel=1e-9, abs=1e-12)
    assert table[:, 0].max() <= w.max() + 1e-9


def test_a_ring_tire_feels_the_bump_early_and_costs_no_more_than_a_point_tire(one_bump_run):
    v = 12.0 / 3.6
    t_centre = 1.20 / v
    point = simulate(one_bump_run, 0.5, dt_s=5e-4)
    ring = simulate(one_bump_run, 0.5, dt_s=5e-4, effects={"tire_enveloping": {
        "model": "ring", "ring_radius_m": 0.3, "footprint_m": 0.05}})
    before = point.t < t_centre - 0.02
    assert np.all(np.abs(point.tire_force[before]) < 1e-6)
    assert ring.tire_force[before].max() > 20.0
    assert ring.road.min() > -1e-12  # the effective road is a lifted, smoothed road: never a hole
    with pytest.raises(ValueError, match="point tire"):
        simulate(one_bump_run.model_copy(update={"rig": one_bump_run.rig.model_copy(update={
            "tire": one_bump_run.rig.tire.model_copy(update={"model": "area"})})}), 0.1,
            effects={"tire_enveloping": {"model": "ring", "ring_radius_m": 0.3}})
