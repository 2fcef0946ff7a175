"""The docs' example FMU (examples/fmu/quarter_car_fmu.py, another lab's quarter car made with
PythonFMU, none of our code in it) built with PythonFMU's own command and driving the demo program.

Run as the docs run it, through the `camdrum` command in a subprocess: an FMU made by PythonFMU runs
inside the importing interpreter, and its library can corrupt the heap while Python finalises
(upstream NTNU-IHB/PythonFMU#228); the command then ends its process without the finalisation
(camdrum/cli.py, `_end_process`), so the exit code is the run's own.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("fmpy", reason="FMPy (the test extra) runs the FMUs")
pytest.importorskip("pythonfmu", reason="PythonFMU (the test extra) builds the FMUs")

REPO = Path(__file__).resolve().parents[2]


def test_the_example_quarter_car_fmu_drives_the_demo_program(tmp_path):
    built = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f",
                            str(REPO / "examples" / "fmu" / "quarter_car_fmu.py")],
                           cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert built.returncode == 0, built.stderr
    assert (tmp_path / "QuarterCar.fmu").is_file()
    run = subprocess.run([sys.executable, "-m", "camdrum.cli", "run",
                          "--plant", "fmu:QuarterCar.fmu", "--fmu-map", str(REPO / "examples/fmu/quarter_car_map.yaml"),
                          "--timeout", "8", "--no-trace", "-q", "--json", "s.json"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert run.returncode == 1, run.stderr[-2000:]      # 1: cut short by --timeout, never an abort at exit
    summary = json.loads((tmp_path / "s.json").read_text())
    assert summary["plant"]["kind"] == "FmuPlant" and summary["ended_by"] == "timeout"
    assert [s["speed_kmh_reached"] for s in summary["steps"]][:2] == [12.0, 18.0]   # the demo's first two speeds
    oil = summary["plant"]["thermocouples_c"][0]
    assert 22.0 < oil < 40.0        # the FMU's damper temperature, in K in the FMU, warmed by the bumps
