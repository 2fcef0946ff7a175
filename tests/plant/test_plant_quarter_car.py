"""The quarter car: SPEC §5's equations as written, equilibrium, energy, convergence."""
from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from drive_sim.plant import simulate
from drive_sim.plant.road import pack_cams, road_profile


def _spec_reference(run, duration_s, t_eval):
    """SPEC §5's two equations integrated independently (scipy, tight tolerances)."""
    rig = run.rig
    m1, m2, k1 = rig.m1_kg, rig.m2_kg, rig.spring.k_N_per_m
    cc, cr = rig.damper.c_compression_Ns_per_m, rig.damper.c_rebound_Ns_per_m
    k2, c2 = rig.tire.k_N_per_m, rig.tire.c_Ns_per_m
    v = run.drum.speed_kmh / 3.6
    circ = 2 * np.pi * run.drum.radius_m
    cams = pack_cams(run.cams)

    def road(t):
        s = v * t
        w = road_profile(np.array([s]), cams, circ)[0]
        dw = (road_profile(np.array([s + 1e-7]), cams, circ)[0]
              - road_profile(np.array([s - 1e-7]), cams, circ)[0]) / 2e-7 * v
        return w, dw

    def f(t, y):
        x1, v1, x2, v2 = y
        w, dw = road(t)
        c1 = cc if v2 - v1 > 0 else cr
        a1 = (k1 * (x2 - x1) + c1 * (v2 - v1)) / m1
        a2 = (k1 * (x1 - x2) + c1 * (v1 - v2) + k2 * (w - x2) + c2 * (dw - v2)) / m2
        return [v1, a1, v2, a2]

    sol = solve_ivp(f, (0, duration_s), [0, 0, 0, 0], t_eval=t_eval, rtol=1e-9, atol=1e-12,
                    max_step=2e-5, method="RK45")
    return sol.y


def test_kernel_is_spec_equations_as_written(one_bump_run):
    res = simulate(one_bump_run, 0.6, output_rate_hz=1000)
    ref = _spec_reference(one_bump_run, 0.6, res.t)
    peak = np.abs(ref[2] - ref[0]).max()
    assert peak > 0.01  # the bump really moves the suspension
    np.testing.assert_allclose(res.travel, ref[2] - ref[0], atol=2e-3 * peak)
    np.testing.assert_allclose(res.sprung, ref[0], atol=2e-3 * np.abs(ref[0]).max())


def test_damper_uses_compression_coefficient_only_in_compression(one_bump_run):
    res = simulate(one_bump_run, 0.6)
    v, f = res.damper_velocity, res.damper_force
    comp, reb = v > 1e-3, v < -1e-3
    assert comp.any() and reb.any()
    np.testing.assert_allclose(f[comp] / v[comp], 900.0)
    np.testing.assert_allclose(f[reb] / v[reb], 1800.0)


def test_run_starts_in_equilibrium_on_a_flat_drum(flat_run):
    for effects in ({}, {"tire_enveloping": {}}, {"tire_enveloping": {"model": "volume"}},
                    {"wheel_lift": {}, "frame_coupling": {"gain": 0.5}}):
        res = simulate(flat_run, 0.3, effects=effects)
        for signal in (res.sprung, res.unsprung, res.travel, res.tire_force):
            assert np.abs(signal).max() < 1e-9, effects


def test_energy_balance_on_a_flat_drum(flat_run):
    """Mechanical energy lost = energy the damper (and tire damping) dissipated."""
    res = simulate(flat_run, 1.0, initial=(0.01, 0.0, 0.0, 0.0))
    p = res.params

    def mechanical(i):
        return (0.5 * p["m1"] * res.sprung_velocity[i] ** 2 + 0.5 * p["m2"] * res.unsprung_velocity[i] ** 2
                + 0.5 * p["spring_k"] * res.travel[i] ** 2 + 0.5 * p["k2"] * res.unsprung[i] ** 2)

    lost = mechanical(0) - mechanical(-1)
    assert lost > 0.99 * mechanical(0)  # it has come to rest
    np.testing.assert_allclose(res.energy_damper[-1] + res.energy_tire[-1], lost, rtol=1e-6)
    no_tire_damping = flat_run.with_values({"rig.tire.c_Ns_per_m": 0.0})
    res0 = simulate(no_tire_damping, 1.0, initial=(0.01, 0.0, 0.0, 0.0))
    assert res0.energy_tire[-1] == 0.0
    np.testing.assert_allclose(res0.energy_damper[-1], mechanical(0), rtol=1e-3)


def test_convergence_halving_the_step_changes_peak_travel_below_one_percent(qc_run):
    """Justifies the default 0.1 ms RK4 step, for the point and the area tire."""
    for effects in ({}, {"tire_enveloping": {}, "wheel_lift": {}}):
        peaks = []
        for dt in (1e-4, 5e-5):
            res = simulate(qc_run, 1.0, dt_s=dt, effects=effects)
            peaks.append((res.travel.max(), res.travel.min()))
        (c1, r1), (c2, r2) = peaks
        assert abs(c1 - c2) / abs(c2) < 0.01, effects
        assert abs(r1 - r2) / abs(r2) < 0.01, effects


@settings(max_examples=12, deadline=None)
@given(m1=st.floats(5, 200), m2=st.floats(1, 30), k1=st.floats(5e3, 2e5), cc=st.floats(50, 3000),
       cr=st.floats(50, 3000), k2=st.floats(5e4, 5e5), c2=st.floats(0, 500), x1=st.floats(-0.02, 0.02))
def test_energy_balance_holds_for_any_quarter_car(flat_run, m1, m2, k1, cc, cr, k2, c2, x1):
    run = flat_run.with_values({"rig.m1_kg": m1, "rig.m2_kg": m2, "rig.spring.k_N_per_m": k1,
                                "rig.damper.c_compression_Ns_per_m": cc, "rig.damper.c_rebound_Ns_per_m": cr,
                                "rig.tire.k_N_per_m": k2, "rig.tire.c_Ns_per_m": c2})
    res = simulate(run, 0.2, initial=(x1, 0.0, 0.0, 0.0))
    energy = (0.5 * m1 * res.sprung_velocity ** 2 + 0.5 * m2 * res.unsprung_velocity ** 2
              + 0.5 * k1 * res.travel ** 2 + 0.5 * k2 * res.unsprung ** 2)
    balance = energy + res.energy_damper + res.energy_tire
    # RK4 truncation at the damper's kink stays near 1e-6 of the initial energy; a wrong term is O(1).
    assert np.abs(balance - energy[0]).max() <= 1e-4 * energy[0] + 1e-12
