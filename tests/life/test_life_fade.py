"""Issue 26 item 2: the damper's heating (temperature_fade) on two time scales, against the full simulation."""
from __future__ import annotations

import pytest

from life.steady import run_life
from networks.program_file import parse_program

FADE = {"effects.temperature_fade.alpha_per_K": 0.003, "effects.temperature_fade.C_J_per_K": 400.0,
        "effects.temperature_fade.G_W_per_K": 8.0}
PROGRAM = "name: f\nsteps:\n  - {speed_kmh: 25, rotations: 100}\n"


@pytest.fixture(scope="module")
def runs(quarter_car):
    prog = parse_program(PROGRAM)
    run = quarter_car.with_values(FADE)
    return run_life(run, prog), run_life(run, prog, shortcut=False), run_life(quarter_car, prog)


def test_the_fast_response_is_solved_again_as_the_temperature_moves(runs):
    life, full, _ = runs
    step = life.steps[0]
    assert step.steady == "periodic" and step.resolves >= 5  # the temperature moved, the period was found again
    assert step.simulated_revolutions < 0.8 * full.steps[0].simulated_revolutions  # and the shortcut paid


def test_fade_figures_within_the_goals_of_the_full_simulation(runs):
    """Damage within 5 % (measured ~0.3 %), while ignoring the fade is off by 15–25 %."""
    life, full, none = runs
    a, b, c = life.total.as_dict(), full.total.as_dict(), none.total.as_dict()
    for k in ("damage_damper", "damage_spring"):
        assert a[k] == pytest.approx(b[k], rel=0.05)
        assert abs(c[k] / b[k] - 1) > 0.1  # the fade matters here: a test that ignored it would fail
    assert a["energy_damper_J"] == pytest.approx(b["energy_damper_J"], rel=0.005)
    assert a["peak_compression_m"] == pytest.approx(b["peak_compression_m"], abs=1e-4)
