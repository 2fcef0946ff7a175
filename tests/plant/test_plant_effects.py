"""Each of the discovery's effect terms does what it claims, and is off unless asked."""
from __future__ import annotations

import numpy as np
import pytest

from drive_sim.plant import EFFECT_IDS, simulate

FLAT_START = (0.0, 0.0, 0.0, 0.0)


@pytest.fixture(scope="module")
def base(one_bump_run):
    return simulate(one_bump_run, 0.8)


def test_every_spec_effect_id_is_known():
    spec_ids = {"tire_enveloping", "frame_coupling", "wheel_lift", "tire_damping", "coulomb_friction",
                "gas_spring", "bump_stop", "damper_compliance", "temperature_fade", "speed_error",
                "sensor_lag"}
    assert spec_ids <= set(EFFECT_IDS)


def test_unknown_effect_or_parameter_is_rejected(one_bump_run):
    with pytest.raises(ValueError):
        simulate(one_bump_run, 0.1, effects={"tire_wobble": {}})
    with pytest.raises(ValueError):
        simulate(one_bump_run, 0.1, effects={"coulomb_friction": {"F_c": 10}})


def test_coulomb_friction_dissipates_and_calms_free_decay(flat_run):
    free = simulate(flat_run, 0.6, initial=(0.01, 0.0, 0.0, 0.0))
    fric = simulate(flat_run, 0.6, initial=(0.01, 0.0, 0.0, 0.0),
                    effects={"coulomb_friction": {"F_c_N": 30.0}})
    assert free.energy_friction[-1] == 0.0
    assert fric.energy_friction[-1] > 0.0
    assert np.all(np.diff(fric.energy_friction) >= -1e-12)  # friction never gives energy back
    extra = fric.suspension_force - fric.spring_force - fric.damper_force
    moving = np.abs(fric.damper_velocity) > 0.05
    np.testing.assert_allclose(np.abs(extra[moving]), 30.0, rtol=1e-3)
    assert np.all(np.sign(extra[moving]) == np.sign(fric.damper_velocity[moving]))


def test_bump_stop_acts_only_beyond_x0(one_bump_run, base):
    x0 = 0.5 * base.travel.max()
    res = simulate(one_bump_run, 0.8, effects={"bump_stop": {"k_N_per_m": 2e5, "x0_m": x0}})
    extra = res.suspension_force - res.spring_force - res.damper_force
    inside, beyond = res.travel <= x0, res.travel > x0 + 1e-4
    assert beyond.any()
    assert np.abs(extra[inside]).max() < 1e-9  # only the round-off of the sum
    np.testing.assert_allclose(extra[beyond], 2e5 * (res.travel[beyond] - x0), rtol=1e-6, atol=1e-8)
    assert res.travel.max() < base.travel.max()


def test_gas_spring_is_progressive(one_bump_run):
    res = simulate(one_bump_run, 0.8, effects={"gas_spring": {"p0A_N": 200.0, "L_m": 0.1, "gamma": 1.4}})
    extra = res.suspension_force - res.spring_force - res.damper_force
    u = res.travel
    expected = 200.0 * ((0.1 / (0.1 - u)) ** 1.4 - 1.0)
    np.testing.assert_allclose(extra, expected, rtol=1e-9, atol=1e-9)
    pos = u > 1e-3
    assert np.all(extra[pos] / u[pos] > 200.0 * 1.4 / 0.1 * 0.999)  # stiffer than its linearisation


def test_damper_compliance_makes_the_force_lag_velocity(one_bump_run, base):
    res = simulate(one_bump_run, 0.8, effects={"damper_compliance": {"k_s_N_per_m": 2e5}})
    # Without compliance the force is c·v at once; with it, the peak force comes later.
    assert res.t[np.argmax(res.damper_force)] > base.t[np.argmax(base.damper_force)]
    assert res.damper_force.max() < base.damper_force.max()
    assert res.energy_damper[-1] > 0.0


def test_temperature_fade_warms_the_oil_and_weakens_damping(one_bump_run, base):
    fade = {"temperature_fade": {"alpha_per_K": 0.02, "C_J_per_K": 2.0, "G_W_per_K": 0.1, "T0_C": 20.0}}
    res = simulate(one_bump_run, 0.8, effects=fade)
    assert np.all(base.oil_temperature == 20.0)
    assert res.oil_temperature[-1] > 25.0
    # Heat balance: stored C·ΔT plus what G carried away is the damper's dissipation.
    cooled = np.trapezoid(0.1 * (res.oil_temperature - 20.0), res.t)
    np.testing.assert_allclose(2.0 * (res.oil_temperature[-1] - 20.0) + cooled, res.energy_damper[-1],
                               rtol=1e-3)
    comp = res.damper_velocity > 0.05
    late = comp & (res.oil_temperature > 25.0)
    assert late.any()
    ratio = res.damper_force[late] / res.damper_velocity[late]
    np.testing.assert_allclose(ratio, 900.0 * (1 - 0.02 * (res.oil_temperature[late] - 20.0)), rtol=2e-2)


def test_tire_damping_overrides_c2(one_bump_run, base):
    res = simulate(one_bump_run, 0.8, effects={"tire_damping": {"c_Ns_per_m": 600.0}})
    assert res.params["c2"] == 600.0 and base.params["c2"] == 60.0
    assert res.energy_tire[-1] > 3 * base.energy_tire[-1]  # ten times c2, though the motion changes too


def test_speed_error_moves_the_bump_in_time(one_bump_run, base):
    res = simulate(one_bump_run, 0.8, effects={"speed_error": {"factor": 1.05}})
    t_base = base.t[np.argmax(base.road > 1e-6)]
    t_fast = res.t[np.argmax(res.road > 1e-6)]
    np.testing.assert_allclose(t_fast, t_base / 1.05, atol=2 * res.dt_s)


def test_sensor_lag_delays_the_travel_output_only(one_bump_run, base):
    res = simulate(one_bump_run, 0.8, effects={"sensor_lag": {"tau_s": 0.01}})
    np.testing.assert_array_equal(res.travel_true, base.travel)
    assert res.t[np.argmax(res.travel)] > base.t[np.argmax(base.travel)] + 0.003
    np.testing.assert_array_equal(base.travel, base.travel_true)


def test_sensor_lag_starts_settled_at_an_initial_travel(flat_run):
    res = simulate(flat_run, 0.05, initial=(-0.01, 0.0, 0.0, 0.0), effects={"sensor_lag": {"tau_s": 0.02}})
    assert res.travel[0] == pytest.approx(0.01)
