"""The steady-state shortcut: honest against the full simulation, flat in rotations, PLC step semantics."""
from __future__ import annotations

import numpy as np
import pytest

from drive_sim.plant.config import load_run
from life.report import HONESTY_GOALS, format_report, honesty, life_report
from life.settings import Convergence, LifeSettings, Thermometer
from life.steady import periodic_after, run_life, schedule
from networks.program_file import parse_program

from .conftest import EXAMPLES


def test_shortcut_is_within_the_goals_of_the_full_simulation(quarter_car, short_program):
    """Damage within 1 %, peak travel within 0.1 mm, temperatures within 0.5 °C (measured, reported)."""
    check = honesty(quarter_car, short_program)
    assert check["damage_spring_error"] <= HONESTY_GOALS["damage"]
    assert check["damage_damper_error"] <= HONESTY_GOALS["damage"]
    assert check["peak_travel_error_mm"] <= HONESTY_GOALS["peak_travel_mm"]
    assert check["temperature_error_c"] <= HONESTY_GOALS["temperature_c"]
    assert check["energy_damper_error"] < 1e-3
    b_life, b_full = check["bottoming_events"]
    assert b_life == b_full
    assert check["goals_met"] and check["steady"] == ["periodic", "stop"]


def test_cost_is_flat_in_the_steady_part(quarter_car):
    """Ten and ten thousand times the rotations simulate the same revolutions; the figures scale with the count."""
    def prog(n):
        return parse_program(f"name: p\nsteps:\n  - {{speed_kmh: 20, rotations: {n}}}\n")
    small, big = run_life(quarter_car, prog(30)), run_life(quarter_car, prog(30_000))
    s_small, s_big = small.steps[0], big.steps[0]
    assert s_small.steady == s_big.steady == "periodic"
    assert s_big.simulated_revolutions == pytest.approx(s_small.simulated_revolutions, abs=1.0)
    assert s_big.repeated_revolutions == s_small.repeated_revolutions + 29_970
    per_rev = (s_big.tally.energy_damper_J - s_small.tally.energy_damper_J) / 29_970
    steady_rev = s_small.tally.energy_damper_J / 30
    assert per_rev == pytest.approx(steady_rev, rel=0.05)
    assert big.total.revolutions == pytest.approx(30_000 + big.steps[-1].tally.revolutions, abs=1e-6)


def test_schedule_follows_the_plc():
    """The last step of the last pass runs on to the count limit; a lower limit cuts the program short."""
    p = parse_program("name: p\nsteps:\n  - {speed_kmh: 12, rotations: 10}\n  - {speed_kmh: 18, rotations: 20}\n"
                      "cycles: 2\ncount_limit: 75\n")
    plan = schedule(p)
    assert [(s.step, s.cycle, s.rotations) for s in plan] == [(1, 1, 10), (2, 1, 20), (1, 2, 10), (2, 2, 35)]
    short = schedule(p.model_copy(update={"count_limit": 25}))
    assert [(s.step, s.cycle, s.rotations) for s in short] == [(1, 1, 10), (2, 1, 15)]


def test_steps_shorter_than_their_ramp(quarter_car):
    """The demo's few rotations end during the ramps: every rotation is still counted, none repeated."""
    demo = parse_program("name: d\nsteps:\n  - {speed_kmh: 12, rotations: 1}\n  - {speed_kmh: 45, rotations: 2}\n")
    r = run_life(quarter_car, demo)
    assert [s.steady for s in r.steps] == ["transient", "transient", "stop"]
    assert r.steps[1].planned.end_rotation == 3
    assert sum(s.tally.revolutions for s in r.steps[:2]) == pytest.approx(3.0, abs=0.01)
    assert all(s.repeated_revolutions == 0 for s in r.steps)


def test_period_detection():
    conv = Convergence(tol_x_m=1e-6, tol_v_m_per_s=1e-6, tol_force_N=1e-6, consecutive=2, max_period=3)
    a, b = np.zeros(5), np.ones(5)
    assert periodic_after([a, b, a, b, a], conv) == 2
    assert periodic_after([b, a, a, a], conv) == 1
    assert periodic_after([b, a, b], conv) == 0  # only one comparison at lag 2 so far
    assert periodic_after([a, b, 2 * b, 3 * b, 4 * b], conv) == 0


def test_a_response_that_never_repeats_is_sampled_and_said_so():
    """The front fork at 45 km/h hops chaotically: after max_revolutions the step is 'stationary'."""
    run = load_run(EXAMPLES / "front_fork.yaml")
    prog = parse_program("name: f\nsteps:\n  - {speed_kmh: 45, rotations: 400}\n")
    settings = LifeSettings(convergence=Convergence(max_revolutions=8, sample_revolutions=4))
    r = run_life(run, prog, settings)
    step = r.steps[0]
    assert step.steady == "stationary" and step.period == 4
    assert step.repeated_revolutions > 300
    rep = life_report(r)
    assert rep["steps"][0]["steady"] == "stationary"
    assert rep["total"]["lift_offs"] > 0
    assert "1 step(s) never repeat (stationary" in format_report(rep) and "sample of 4 revolutions" in format_report(rep)


def test_report_is_json_ready_and_complete(quarter_car, short_program):
    import json

    limits = (Thermometer(active=True, upper_c=30.0), Thermometer(), Thermometer(), Thermometer())
    rep = life_report(run_life(quarter_car, short_program, LifeSettings(interlock=limits)))
    text = json.dumps(rep)
    assert "NaN" not in text and "Infinity" not in text
    t = rep["total"]
    for key, outside in (("travel_histogram", "travel_outside_histogram_s"),
                         ("velocity_histogram", "velocity_outside_histogram_s")):
        assert sum(t[key]["time_s"]) + t[outside] == pytest.approx(rep["test_duration_s"], rel=1e-9)
    assert t["fatigue"]["damper"]["cycles"] > 0 and t["damage_damper"] > 0
    trip = rep["thermal"]["interlock_trip"]  # the SPEC quarter car's ~300 W heats its oil fast
    assert trip["thermometer"] == 1 and trip["step"] == 1 and trip["temperature_c"] == pytest.approx(30.0, abs=0.05)
    assert 0 < trip["rotation"] <= 20


def test_traced_revolutions_are_on_the_drums_own_angle(quarter_car):
    """Every step's traced block sits on the same drum angle: the 50 mm cam tops out at (s0 + L/2) / R."""
    prog = parse_program("name: p\nsteps:\n  - {speed_kmh: 12, rotations: 40}\n  - {speed_kmh: 35, rotations: 60}\n")
    r = run_life(quarter_car, prog)
    cam = quarter_car.cams[0]
    top_deg = np.degrees((cam.s0_m + cam.length_m / 2) / quarter_car.drum.radius_m)
    for step in r.steps[:2]:
        assert step.steady == "periodic"
        angle, road = np.mod(step.block_angle, 360.0), np.asarray(step.block_road_m)
        assert road.max() == pytest.approx(cam.height_m, rel=0.01)
        assert angle[np.argmax(road)] == pytest.approx(top_deg, abs=1.0)
