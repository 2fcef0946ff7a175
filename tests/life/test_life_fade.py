"""Issue 26 item 2: the damper's heating (temperature_fade) on two time scales, against the independent
reference (life/reference.py), which integrates the fade continuously with every step."""
from __future__ import annotations

import pytest

from life.reference import reference
from life.steady import run_life
from networks.program_file import parse_program

FADE = {"effects.temperature_fade.alpha_per_K": 0.003, "effects.temperature_fade.C_J_per_K": 400.0,
        "effects.temperature_fade.G_W_per_K": 8.0}
PROGRAM = "name: f\nsteps:\n  - {speed_kmh: 25, rotations: 100}\n"


@pytest.fixture(scope="module")
def runs(quarter_car):
    prog = parse_program(PROGRAM)
    run = quarter_car.with_values(FADE)
    return run_life(run, prog), reference(run, prog), run_life(quarter_car, prog)


def test_the_fast_response_is_solved_again_as_the_temperature_moves(runs):
    life, full, _ = runs
    step = life.steps[0]
    assert step.steady == "periodic" and step.resolves >= 5  # the temperature moved, the period was found again
    assert step.simulated_revolutions < 0.8 * full.rotations  # and the shortcut paid


def test_fade_figures_within_the_goals_of_the_reference(runs):
    """Damage within 5 % (measured ~0.3 %), while ignoring the fade is off by 15–25 %."""
    life, ref, none = runs
    a, c = life.total.as_dict(), none.total.as_dict()
    for k in ("damage_damper", "damage_spring"):
        assert a[k] == pytest.approx(getattr(ref, k), rel=0.05)
        assert abs(c[k] / getattr(ref, k) - 1) > 0.1  # the fade matters here: a test that ignored it would fail
    assert a["energy_damper_J"] == pytest.approx(ref.energy_damper_J, rel=0.005)
    assert a["peak_compression_m"] == pytest.approx(ref.peak_compression_m, abs=1e-4)
