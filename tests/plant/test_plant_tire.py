"""The tire: enveloping, wheel lift, the ray model's smoothness, frame coupling."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from drive_sim.plant import simulate
from drive_sim.plant.tire import ray_angles, relative_cams, segment_area, tire_area
from tests.plant.conftest import at_speed

R_WHEEL, R_TIRE, DRUM_R = 0.36, 0.054, 0.5305
CIRC = 2 * np.pi * DRUM_R
PHI = ray_angles(180)
SIN, COS = np.sin(PHI), np.cos(PHI)
BUMP = np.array([[1.2, 0.2, 0.05]])


def _area(h0, s_c=2.5, h0dot=0.0, v=3.33, cams=BUMP, volume=False, sin=SIN, cos=COS):
    rel = np.empty_like(cams)
    relative_cams(s_c, cams, CIRC, rel)
    return tire_area(h0, h0dot, v, rel, DRUM_R, False, R_WHEEL, R_TIRE, sin, cos, volume,
                     np.zeros((3, sin.shape[0])))


def test_area_tire_feels_the_bump_before_the_wheel_centre_point_tire_does_not(one_bump_run):
    """Thesis §2.5 / fig. 10: 50 mm bump at 12 km/h."""
    v = 12.0 / 3.6
    t_centre = 1.20 / v  # the bump's start reaches the wheel centre
    point = simulate(one_bump_run, 0.5)
    area = simulate(one_bump_run, 0.5, effects={"tire_enveloping": {}})
    before = point.t < t_centre - 1e-9
    assert np.all(point.tire_force[before] == 0.0)
    early = area.t < t_centre - 0.005  # still 17 mm of road before the bump meets the centre
    assert area.tire_force[early].max() > 20.0
    first = area.t[np.argmax(area.tire_force > 1.0)]
    assert first < t_centre - 0.005


def test_wheel_lift_at_45_kmh_force_exactly_minus_n_eq_while_airborne(one_bump_run):
    for effects in ({"wheel_lift": {}}, {"wheel_lift": {}, "tire_enveloping": {}}):
        res = simulate(at_speed(one_bump_run, 45.0), 0.8, effects=effects)
        airborne = res.contact == 0
        assert airborne.sum() * res.dt_s > 0.02, "the wheel should leave the drum"
        assert np.all(res.tire_force[airborne] == -res.n_eq)
        assert res.tire_force.min() == -res.n_eq  # never below
    pulls = simulate(at_speed(one_bump_run, 45.0), 0.8)  # the plain point tire may pull
    assert pulls.tire_force.min() < -2 * pulls.n_eq


def test_interpolated_rays_have_no_stair_step_in_stiffness():
    """Stiffness dA/dδ over a fine sweep of deflection changes smoothly; the naive ray sum jumps."""
    d = np.linspace(0.0005, 0.004, 701)
    area = np.array([_area(x)[0] for x in d])
    naive = np.array([np.clip(R_WHEEL - (R_WHEEL - x) / COS, 0, R_TIRE).sum() for x in d])
    stiff, stiff_naive = np.diff(area), np.diff(naive)
    jump = np.abs(np.diff(stiff)).max() / stiff.mean()
    jump_naive = np.abs(np.diff(stiff_naive)).max() / stiff_naive.mean()
    assert jump_naive > 0.05  # one more ray touching: a visible step
    assert jump < 0.01


def test_area_grows_with_deflection_and_volume_variant_is_close_in_shape():
    a = [_area(x)[0] for x in (0.001, 0.002, 0.004)]
    v = [_area(x, volume=True)[0] for x in (0.001, 0.002, 0.004)]
    assert a[0] < a[1] < a[2] and v[0] < v[1] < v[2]
    assert _area(-0.001)[3] == 0  # the road below the tire: nothing touches
    seg, dseg = segment_area(R_TIRE, R_TIRE)
    np.testing.assert_allclose(seg, np.pi * R_TIRE ** 2 / 2)  # half the cross-section
    np.testing.assert_allclose(dseg, 2 * R_TIRE)


@settings(max_examples=25, deadline=None)
@given(s_c=st.floats(0.8, 1.7), h0=st.floats(0.0005, 0.01), h0dot=st.floats(-1.0, 1.0))
def test_area_rate_matches_the_time_derivative(s_c, h0, h0dot):
    v, dt = 3.33, 1e-7
    a_p = _area(h0 + h0dot * dt, s_c + v * dt)[0]
    a_m = _area(h0 - h0dot * dt, s_c - v * dt)[0]
    _, rate, _, _ = _area(h0, s_c, h0dot, v)
    numeric = (a_p - a_m) / (2 * dt)
    assert abs(rate - numeric) <= 1e-3 * max(abs(numeric), 1e-4) + 1e-7


def test_frame_coupling_changes_unsprung_motion_not_equilibrium(one_bump_run, flat_run):
    plain = simulate(one_bump_run, 0.8)
    coupled = simulate(one_bump_run, 0.8, effects={"frame_coupling": {"gain": 0.8}})
    assert np.abs(plain.unsprung - coupled.unsprung).max() > 1e-3
    still = simulate(flat_run, 0.3, effects={"frame_coupling": {"gain": 0.8}})
    assert np.abs(still.unsprung).max() == 0.0 and np.abs(still.sprung).max() == 0.0


def test_volume_variant_differs_little_from_the_area_tire(one_bump_run):
    """Thesis §2.5: the volume model was tried and gave very small differences."""
    area = simulate(one_bump_run, 0.6, effects={"tire_enveloping": {"model": "area"}, "wheel_lift": {}})
    volume = simulate(one_bump_run, 0.6, effects={"tire_enveloping": {"model": "volume"}, "wheel_lift": {}})
    assert not np.array_equal(area.travel, volume.travel)
    assert abs(volume.travel.max() - area.travel.max()) < 0.1 * area.travel.max()
