"""Spring and damper tables, the road, drum curvature."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from drive_sim.plant import simulate
from drive_sim.plant.config import TableDamper, TableSpring
from drive_sim.plant.damper import damper_force
from drive_sim.plant.road import pack_cams, road_height, road_profile
from drive_sim.plant.spring import spring_force

XC = np.array([0.0, 0.01, 0.02, 0.03])
FC = np.array([0.0, 100.0, 220.0, 400.0])
XR = XC.copy()
FR = np.array([0.0, 90.0, 200.0, 350.0])
TV = np.linspace(-1.0, 1.0, 36)
TF = np.where(TV > 0, 800 * TV, 1500 * TV) + 50 * np.sin(3 * TV)


def test_spring_table_branches_by_velocity_and_is_shifted_by_initial_compression():
    x_init, f_static = 0.01, 100.0
    assert spring_force(0.0, 0.1, 0.0, True, XC, FC, XR, FR, x_init, f_static) == 0.0  # equilibrium
    comp = spring_force(0.01, 0.1, 0.0, True, XC, FC, XR, FR, x_init, f_static)
    reb = spring_force(0.01, -0.1, 0.0, True, XC, FC, XR, FR, x_init, f_static)
    assert comp == 220.0 - 100.0 and reb == 200.0 - 100.0
    beyond = spring_force(0.03, 0.1, 0.0, True, XC, FC, XR, FR, x_init, f_static)
    assert beyond == 400.0 + 180.0 - 100.0  # the last segment's slope continues
    assert spring_force(0.01, 0.0, 3e4, False, XC, FC, XR, FR, 0.0, 0.0) == 300.0


@settings(max_examples=40, deadline=None)
@given(v=st.floats(-3.0, 3.0))
def test_damper_table_interpolates_and_keeps_the_end_ratio_outside(v):
    f = damper_force(v, 0.0, 0.0, True, TV, TF)
    if -1.0 <= v <= 1.0:
        np.testing.assert_allclose(f, np.interp(v, TV, TF), atol=1e-9)
    elif v > 1.0:
        np.testing.assert_allclose(f, TF[-1] * v, rtol=1e-12)
    else:
        np.testing.assert_allclose(f, TF[0] / TV[0] * v, rtol=1e-12)
    if abs(v) > TV[1] - TV[0]:
        assert np.sign(f) == np.sign(v)


def test_tables_run_through_the_kernel(one_bump_run):
    rig = one_bump_run.rig.model_copy(update={
        "spring": TableSpring(compression_travel_m=list(XC * 3), compression_force_N=list(FC * 30),
                              rebound_travel_m=list(XR * 3), rebound_force_N=list(FR * 30),
                              initial_compression_m=0.005),
        "damper": TableDamper(velocity_m_per_s=list(TV), force_N=list(TF))})
    res = simulate(one_bump_run.model_copy(update={"rig": rig}), 0.6)
    assert res.travel.max() > 0.005
    np.testing.assert_allclose(res.damper_force, [damper_force(v, 0, 0, True, TV, TF) for v in res.damper_velocity])


def test_cosine_cam_matches_spec_formula_and_wraps_around_the_drum():
    cams = pack_cams([type("C", (), {"s0_m": 3.2, "length_m": 0.2, "height_m": 0.05})()])
    circ = 2 * np.pi * 0.5305
    for s in (3.25, 3.3):
        w, _ = road_height(s, cams, circ)
        np.testing.assert_allclose(w, 0.025 * (1 - np.cos(2 * np.pi * (s - 3.2) / 0.2)))
    w_wrapped, _ = road_height(0.05 + 1e-3, cams, circ)  # the cam runs over s = C into the next turn
    assert w_wrapped > 0.0
    s = np.linspace(0, circ, 2001)
    np.testing.assert_allclose(road_profile(s, cams, circ), [road_height(x, cams, circ)[0] for x in s])


def test_drum_curvature_softens_the_area_tire(one_bump_run):
    curved = one_bump_run.model_copy(update={"drum": one_bump_run.drum.model_copy(update={"curvature": True})})
    plain = simulate(one_bump_run, 0.5, effects={"tire_enveloping": {}})
    bent = simulate(curved, 0.5, effects={"tire_enveloping": {}})
    assert np.abs(bent.sprung[bent.t < 0.3]).max() < 1e-9  # still starts in equilibrium
    assert bent.params["a_eq"] < plain.params["a_eq"]  # the drum falls away under the tire
    assert not np.allclose(bent.tire_force, plain.tire_force)
