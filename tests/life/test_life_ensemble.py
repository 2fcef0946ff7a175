"""Issue 26 items 1 and 6: each step tested from nudged entry states; regimes named; checked on an independent reference."""
from __future__ import annotations

import pytest

from life.cli import default_run
from life.reference import reference
from life.report import ensemble_report, format_report
from life.settings import parse_settings
from life.steady import run_ensemble
from networks.program_file import parse_program

CHAOTIC = "name: c\nsteps:\n  - {speed_kmh: 35, rotations: 40}\n  - {speed_kmh: 20, rotations: 12}\n"
SMALL = "convergence: {max_revolutions: 12, sample_revolutions: 6}\nensemble: {members: 7}\n"


def test_a_periodic_program_is_screened_and_named_periodic(quarter_car, short_program):
    ens = run_ensemble(quarter_car, short_program)
    assert len(ens.members) == 2  # the screen agreed everywhere: no more members were run
    rep = ensemble_report(ens)
    assert [s["regime"] for s in rep["steps"]] == ["periodic", "periodic", "periodic", "transient only"]
    assert not any(s["distribution"] for s in rep["steps"]) and not rep["total"]["distribution"]
    assert "all 3 entry states converge to period 1" in rep["steps"][0]["regime_reason"]


@pytest.fixture(scope="module")
def chaotic():
    run, prog = default_run(), parse_program(CHAOTIC)
    settings = parse_settings(SMALL, "s.yaml")
    return run, prog, settings, ensemble_report(run_ensemble(run, prog, settings))


def test_a_chaotic_step_is_a_distribution_and_so_is_the_transient_after_it(chaotic):
    _, _, _, rep = chaotic
    first, second = rep["steps"][0], rep["steps"][1]
    assert first["regime"] == "chaotic" and first["distribution"]
    assert "no period within 12 revolutions" in first["regime_reason"]
    b = first["bands"]["damage_damper"]
    assert b["p5"] < b["median"] < b["p95"] and b["min"] < b["max"]
    # the step after it starts from each member's own end of the chaotic step: its transient differs
    assert second["distribution"] and second["bands"]["peak_compression_m"]["max"] > \
        second["bands"]["peak_compression_m"]["min"]
    assert rep["total"]["distribution"] and rep["ensemble"]["entry_states"] == 8
    text = format_report(rep)
    assert "chaotic*" in text and "median [5 %, 95 %]" in text


def test_the_chaotic_band_holds_independent_runs_with_a_nudged_drive(chaotic):
    """Three reference runs (written apart from the engine, every step simulated), the drive ramp nudged
    as on a real bench; the predicted band of total damper damage holds them."""
    run, prog, settings, rep = chaotic
    band = rep["total"]["bands"]["damage_damper"]
    refs = [reference(run, prog, settings, ramp_s_per_50hz=5.0 + 2e-5 * k).damage_damper for k in (1, 2, 3)]
    assert len(set(refs)) == 3  # the nudge matters: three different answers
    assert sum(band["p5"] <= r <= band["p95"] for r in refs) >= 2


def test_a_periodic_program_matches_the_independent_reference(quarter_car):
    prog = parse_program("name: p\nsteps:\n  - {speed_kmh: 12, rotations: 30}\n  - {speed_kmh: 25, rotations: 30}\n")
    ens = run_ensemble(quarter_car, prog)
    ref = reference(quarter_car, prog)
    t = ens.nominal.total.as_dict()
    assert t["damage_damper"] == pytest.approx(ref.damage_damper, rel=0.01)  # measured 2e-5
    assert t["damage_spring"] == pytest.approx(ref.damage_spring, rel=0.01)
    assert t["energy_damper_J"] == pytest.approx(ref.energy_damper_J, rel=1e-3)
    assert abs(t["peak_compression_m"] - ref.peak_compression_m) < 1e-4
    assert t["bottoming_events"] == ref.bottoming_events
    assert t["revolutions"] == pytest.approx(ref.rotations, abs=0.01)
