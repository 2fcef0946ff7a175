"""Front fork and swingarm: exact kinematics reduce to the lever ratios for small motions."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from drive_sim.plant import load_run, simulate
from drive_sim.plant.config import LinearDamper, LinearSpring
from drive_sim.plant.rigs import pack_geometry, rig_geometry, rig_jacobian
from tests.plant.conftest import EXAMPLES

RIGS = ("front_fork", "swingarm")


def _run(name, formulation="exact", **changes):
    run = load_run(EXAMPLES / f"{name}.yaml")
    rig = run.rig.model_copy(update={"formulation": formulation})
    return run.model_copy(update={"rig": rig, **changes})


def _geometry(name):
    return pack_geometry(load_run(EXAMPLES / f"{name}.yaml").rig)


@pytest.mark.parametrize("name", RIGS)
def test_rest_position_is_zero_travel(name):
    code, g = _geometry(name)
    assert rig_geometry(code, g, 0.0, 0.0) == pytest.approx((0.0, 0.0, 0.0), abs=1e-15)


@settings(max_examples=30, deadline=None)
@given(name=st.sampled_from(RIGS), x1=st.floats(-1, 1), x2=st.floats(-1, 1))
def test_exact_reduces_to_lever_ratios_for_small_motions(name, x1, x2):
    """u(q) − J(0)·q shrinks like |q|²: the lever ratios are the exact form's first order."""
    code, g = _geometry(name)
    jac = np.zeros((3, 2))
    rig_jacobian(code, g, 0.0, 0.0, jac)
    errors = []
    for scale in (1e-2, 1e-3):
        q1, q2 = scale * x1, scale * x2
        u = rig_geometry(code, g, q1, q2)[0]
        errors.append(abs(u - (jac[0, 0] * q1 + jac[0, 1] * q2)))
    size = max(abs(x1), abs(x2))
    assert errors[1] <= 5.0 * (1e-3 * size) ** 2 + 1e-12  # O(|q|²), curvature below 5 1/m
    if errors[0] > 1e-10:
        assert errors[1] < errors[0] / 30  # ten times smaller motion: ~100 times smaller error (a first-order gap would give 10)


@pytest.mark.parametrize("name", RIGS)
def test_lever_and_exact_agree_on_a_small_bump(name):
    def small(run):
        return run.model_copy(update={"cams": [c.model_copy(update={"height_m": 0.002}) for c in run.cams[:1]]})

    exact = simulate(small(_run(name, "exact")), 0.6)
    lever = simulate(small(_run(name, "lever")), 0.6)
    peak = np.abs(exact.travel).max()
    assert peak > 1e-4
    assert np.abs(exact.travel - lever.travel).max() < 0.01 * peak


@pytest.mark.parametrize("name", RIGS)
@pytest.mark.parametrize("formulation", ("exact", "lever"))
def test_rigs_start_in_equilibrium(name, formulation):
    res = simulate(_run(name, formulation, cams=[]), 0.2)
    assert np.abs(res.travel).max() < 1e-12 and np.abs(res.tire_force).max() < 1e-9


@pytest.mark.parametrize("name", RIGS)
def test_virtual_work_conserves_energy_in_the_exact_form(name):
    """Forces transferred by the Jacobian: no energy made or lost by the geometry itself."""
    run = _run(name, "exact", cams=[])
    rig = run.rig.model_copy(update={"damper": LinearDamper(c_compression_Ns_per_m=0.0, c_rebound_Ns_per_m=0.0),
                                     "spring": LinearSpring(k_N_per_m=30000.0),
                                     "tire": run.rig.tire.model_copy(update={"model": "point", "lift": False,
                                                                            "frame_coupling": False,
                                                                            "c_Ns_per_m": 0.0})})
    res = simulate(run.model_copy(update={"rig": rig}), 0.3, initial=(0.01, 0.0, 0.0, 0.0))
    p = res.params
    energy = (0.5 * p["m1"] * res.sprung_velocity ** 2 + 0.5 * p["m2"] * res.unsprung_velocity ** 2
              + 0.5 * 30000.0 * res.travel ** 2 + 0.5 * p["k2"] * res.unsprung ** 2)
    assert np.ptp(energy) < 1e-4 * energy[0]
    assert np.abs(res.travel).max() > 1e-3


def test_front_fork_kinematics_by_hand():
    code, g = _geometry("front_fork")
    gamma0 = np.radians(20.0)
    # Wheel up by h with the beam still: the fork shortens along its axis by h/cos γ0.
    u, xw, shift = rig_geometry(code, g, 0.0, 0.01)
    assert u == pytest.approx(0.01 / np.cos(gamma0), rel=1e-12)
    assert xw == pytest.approx(-0.01 * np.tan(gamma0), rel=1e-12)
    assert shift == 0.0
    # Beam up by a small arc: eq. 1.25's shift is −(l1 + l2)·sin(Δα).
    _, _, shift = rig_geometry(code, g, 0.006, 0.0)
    assert shift == pytest.approx(-(0.8 + 0.6) * np.sin(0.006 / 0.6), rel=1e-12)


def test_swingarm_kinematics_by_hand():
    code, g = _geometry("swingarm")
    a, b, c, s = (np.array(p) for p in ([0.90, 0.00], [1.10, -0.06], [1.50, -0.10], [1.05, 0.26]))
    x2 = 0.02
    # Frame still: the swingarm turns about a by β so that c rises by x2.
    rc = c - a
    beta = np.arcsin((rc[1] + x2) / np.hypot(*rc)) - np.arctan2(rc[1], rc[0])
    rot = np.array([[np.cos(beta), -np.sin(beta)], [np.sin(beta), np.cos(beta)]])
    b_new = a + rot @ (b - a)
    expected = np.hypot(*(s - b)) - np.hypot(*(s - b_new))
    u, xw, _ = rig_geometry(code, g, 0.0, x2)
    assert u == pytest.approx(expected, rel=1e-12)
    assert xw == pytest.approx((a + rot @ rc)[0] - c[0], rel=1e-12)
