"""`camdrum validate` end to end: the JSON contract of SPEC §6, the markdown report, and bad input."""
from __future__ import annotations

import json

import pytest

from discovery.cli import main
from discovery.synthetic import make_case


@pytest.fixture(scope="module")
def friction_case(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    case = make_case("coulomb_friction", 5, duration_s=1.6, speed_kmh=35.0, rate_hz=500.0)
    csv_path, run_path = case.write(d, "run1")
    return case, csv_path, run_path, d


def test_validate_writes_the_spec_contract(friction_case, capsys):
    case, csv_path, run_path, d = friction_case
    out, md, plots = d / "r.json", d / "r.md", d / "plots"
    assert main([str(csv_path), "--run", str(run_path), "--json", str(out), "--report", str(md), "--plots", str(plots)]) == 0
    rep = json.loads(out.read_text())
    assert rep["verdict"] == "explained"
    top = rep["findings"][0]
    assert top["effect"] == "coulomb_friction"
    assert set(top) >= {"effect", "parameters", "gain", "evidence"}
    assert top["parameters"]["F_c_N"] == pytest.approx(case.truth["effects.coulomb_friction.F_c_N"], rel=0.2)
    assert 0 < top["gain"] < 1
    assert rep["baseline"]["rmse"] > 0
    gains = [f["gain"] for f in rep["findings"]]
    assert gains == sorted(gains, reverse=True) and rep["findings_order"].startswith("held-out gain")
    text = md.read_text()
    assert "coulomb_friction" in text and "held-out" in text
    assert len(list(plots.glob("*.png"))) == 2
    assert "baseline" in capsys.readouterr().err  # progress on stderr


def test_bad_recording_exits_2_naming_the_line(tmp_path, friction_case, capsys):
    _, _, run_path, _ = friction_case
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,travel_m\n0.000,0\n0.002,0\n0.001,0\n")
    assert main([str(bad), "--run", str(run_path), "--json", str(tmp_path / "x.json")]) == 2
    err = capsys.readouterr().err
    assert "bad.csv" in err and "line 4" in err and "time_s" in err


def test_rate_contradicting_the_run_file_is_an_error(tmp_path, friction_case, capsys):
    _, csv_path, run_path, _ = friction_case
    run2 = tmp_path / "run2.yaml"
    run2.write_text(run_path.read_text() + "sensor: {rate_hz: 100}\n")
    assert main([str(csv_path), "--run", str(run2), "--json", str(tmp_path / "x.json")]) == 2
    assert "contradicts" in capsys.readouterr().err


def test_suspension_run_without_run_file_is_refused(friction_case, tmp_path, capsys):
    _, csv_path, _, _ = friction_case
    assert main([str(csv_path), "--json", str(tmp_path / "x.json")]) == 2
    assert "--run" in capsys.readouterr().err


def test_bench_prints_the_issue_keys_with_a_per_class_breakdown(monkeypatch, capsys):
    """The bench's figures on a one-case kernel suite and the independent suite's two null cases."""
    from discovery import bench
    from discovery.truth import suite as truth_suite

    monkeypatch.setattr(bench, "suite", lambda **kw: [("none", 1022, 1.6, None)])
    nulls = [(s, n) for s, n in truth_suite.independent_suite(models=("first",)) if s.expected == ("none",)]
    monkeypatch.setattr(truth_suite, "independent_suite", lambda **kw: nulls)
    assert bench.main(["--json"]) == 0
    fig = json.loads(capsys.readouterr().out)
    for key in ("cases", "correct", "accuracy", "median_seconds_per_case", "max_seconds_per_case",
                "median_cpu_seconds_per_case", "parameter_median_rel_error", "independent_cases",
                "independent_correct", "independent_accuracy", "independent_per_class", "precision",
                "independent_precision", "independent_precision_per_class", "independent_by_model"):
        assert key in fig
    assert (fig["cases"], fig["correct"]) == (1, 1)
    assert fig["independent_cases"] == 2 and fig["independent_per_class"] == {"none": "2/2"}
    assert fig["independent_accuracy"] == 1.0
    assert fig["independent_precision"] is None  # nothing named on null cases: no cause to be right about
