"""Real recordings from other sources (`data/recordings/`): each one loads through the project's reader
with its columns, units, length and rate, carries a README with its source and licence, and one
trimmed piece runs through `camdrum validate` end to end."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from discovery.cli import main
from discovery.conditions import SIDECAR_NAME, find_sidecar
from discovery.io import read_recording

REPO = Path(__file__).resolve().parents[2]
RECORDINGS = REPO / "data" / "recordings"
BRFD = RECORDINGS / "brfd_friction_damper"
BRFD_CSV = BRFD / "2Hz36lbtension0.5amplitude.csv"
BRFD_30 = BRFD / "2Hz30lbtension0.5amplitude.csv"
INCH, KIP = 0.0254, 4448.2216

FOLDERS = sorted(p for p in RECORDINGS.iterdir() if p.is_dir()) if RECORDINGS.is_dir() else []


def test_there_are_real_recordings():
    assert FOLDERS, f"no recordings under {RECORDINGS}"


@pytest.mark.parametrize("folder", FOLDERS, ids=lambda p: p.name)
def test_every_recording_has_a_readme_naming_source_and_licence(folder):
    readme = (folder / "README.md").read_text(encoding="utf-8")
    assert "## Source and licence" in readme
    assert "Licence:" in readme and "http" in readme


@pytest.mark.parametrize("folder", FOLDERS, ids=lambda p: p.name)
def test_every_csv_loads_and_the_sidecar_lists_exactly_the_csvs(folder):
    csvs = sorted(folder.glob("*.csv"))
    assert csvs
    sidecar, where = find_sidecar(csvs)
    if where is not None:
        assert Path(where).name == SIDECAR_NAME
        assert set(sidecar.files) == {p.name for p in csvs}
    for p in csvs:
        rec = read_recording(p, sidecar=sidecar)
        assert rec.t_ns.size >= 200 and np.all(np.diff(rec.t_ns) > 0)
        assert all(np.all(np.isfinite(v)) for v in rec.channels.values())


def test_brfd_columns_units_length_and_rate():
    sidecar, _ = find_sidecar([BRFD_CSV])
    rec = read_recording(BRFD_CSV, sidecar=sidecar)
    assert rec.kind == "dyno"
    assert rec.t_ns.size == 726
    # every fourth sample of the 1024 Hz original: exact steps of 1/256 s
    assert set(np.diff(rec.t_ns)) == {3_906_250}
    assert rec.rate_hz == pytest.approx(256.0)
    assert rec.t[-1] == pytest.approx(725 / 256)
    x, f = rec.channels["displacement"], rec.channels["force"]
    # 0.5 in stroke amplitude in inches, converted to metres on reading
    assert x.max() == pytest.approx(0.509083 * INCH, rel=1e-5)
    assert x.min() == pytest.approx(-0.507845 * INCH, rel=1e-5)
    # friction force in lbf (kip x 1000), converted to N: the band brake is asymmetric
    assert f.min() == pytest.approx(-5.29141 * KIP, rel=1e-5)
    assert f.max() == pytest.approx(3.85543 * KIP, rel=1e-5)
    assert set(rec.extra) == {"Actuator 1 force (lbf)", "Actuator 2 force (lbf)"}
    assert rec.conditions["setting"] == "brfd_2Hz_0.5in"
    assert rec.conditions["band_tension_lbf"] == 36.0
    # a damper: force times velocity is positive on average (no polarity flip needed)
    v = np.gradient(x, rec.t)
    assert np.mean(f * v) > 0


def test_brfd_30lb_piece_keeps_the_source_clock_and_its_tension():
    sidecar, _ = find_sidecar([BRFD_30])
    rec = read_recording(BRFD_30, sidecar=sidecar)
    assert rec.kind == "dyno" and rec.t_ns.size == 380
    assert rec.t_ns[0] == 1_074_218_750 and set(np.diff(rec.t_ns)) == {3_906_250}
    assert rec.rate_hz == pytest.approx(256.0)
    x, f = rec.channels["displacement"], rec.channels["force"]
    assert x.max() == pytest.approx(0.507904 * INCH, rel=1e-5)
    assert x.min() == pytest.approx(-0.508788 * INCH, rel=1e-5)
    # lower band tension: the self-energising direction loses most of its force
    assert f.min() == pytest.approx(-3.66002 * KIP, rel=1e-5)
    assert rec.conditions["setting"] == "brfd_2Hz_0.5in" and rec.conditions["band_tension_lbf"] == 30.0


def test_validate_on_a_trimmed_piece_of_the_brfd_recording(tmp_path):
    """The run-up is cut off (from 0.9 s): the stroke at full amplitude plus the start of the ramp-down."""
    lines = BRFD_CSV.read_text().splitlines()
    keep = [lines[0]] + [ln for ln in lines[1:] if float(ln.split(",", 1)[0]) >= 0.9]
    piece = tmp_path / BRFD_CSV.name
    piece.write_text("\n".join(keep) + "\n")
    (tmp_path / SIDECAR_NAME).write_text((BRFD / SIDECAR_NAME).read_text())
    out = tmp_path / "report.json"
    assert main([str(piece), "--json", str(out), "--quiet"]) == 0
    rep = json.loads(out.read_text())
    assert rep["kind"] == "dyno" and rep["settings"] == {BRFD_CSV.name: "brfd_2Hz_0.5in"}
    assert rep["verdict"] in ("explained", "unexplained", "none")
    assert np.isfinite(rep["baseline"]["rmse"]) and rep["baseline"]["rmse"] > 0
    # both band-actuator loads were checked against the residual
    assert set(rep["channels"]["checked"]) == {"Actuator 1 force (lbf)", "Actuator 2 force (lbf)"}
    # the force depends on more than the velocity (hysteresis, backlash): something cuts the held-out error
    assert rep["findings"] and rep["findings"][0]["gain"] > 0.2
