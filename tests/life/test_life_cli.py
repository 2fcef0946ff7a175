"""camdrum life as a user runs it: the summary, the JSON, the plots, and clear errors."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from .conftest import EXAMPLES, SHORT


def _life(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "camdrum.cli", "life", *map(str, args)], capture_output=True,
                          text=True, timeout=300, cwd=cwd)


def test_life_writes_report_and_plots(tmp_path):
    prog = tmp_path / "short.yaml"
    prog.write_text(SHORT)
    settings = tmp_path / "life.yaml"
    settings.write_text("bottoming_travel_m: 0.02\ncooling: {method: fan, limit_c: 35}\n"
                        "fatigue:\n  damper: {slope: 6, ref_range_N: 2000, ref_cycles: 1.0e7}\n")
    p = _life(prog, "--run", EXAMPLES / "quarter_car.yaml", "--settings", settings, "--json", tmp_path / "r.json",
              "--plots", tmp_path / "plots")
    assert p.returncode == 0, p.stderr
    assert "periodic" in p.stdout and "Miner damage" in p.stdout and "interlock:" in p.stdout
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rep["settings"]["fatigue"]["damper"]["slope"] == 6
    assert rep["total"]["bottoming_travel_m"] == 0.02
    assert [s["speed_kmh"] for s in rep["steps"]] == [12, 25, 45, 0]
    assert rep["rotations"] > 90 and rep["thermal"]["cooling_method"] == "fan"
    for name in ("temperature", "histograms", "rainflow", "steps", "revolutions"):
        png = tmp_path / "plots" / f"life_{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _life_here(capsys, *args):
    """The same command in this process (the error paths need no fresh interpreter)."""
    from camdrum.cli import main

    code = main(["life", *map(str, args)])
    err = capsys.readouterr().err
    return subprocess.CompletedProcess(args, code, "", err)


def test_bad_inputs_exit_2_with_file_line_and_field(tmp_path, capsys):
    settings = tmp_path / "bad.yaml"
    settings.write_text("cooling:\n  limit_c: warm\n")
    p = _life_here(capsys, "demo", "--settings", settings)
    assert p.returncode == 2 and "bad.yaml:2: cooling.limit_c:" in p.stderr and "Traceback" not in p.stderr
    prog = tmp_path / "prog.yaml"
    prog.write_text("name: x\nsteps:\n  - {speed_kmh: 13, rotations: 10}\n")
    p = _life_here(capsys, prog)
    assert p.returncode == 2 and "prog.yaml:3" in p.stderr and "preset" in p.stderr
    run = tmp_path / "run.yaml"
    run.write_text((EXAMPLES / "quarter_car.yaml").read_text().replace("k_N_per_m: 30000", "k_N_per_m: -1"))
    p = _life_here(capsys, "demo", "--run", run)
    assert p.returncode == 2 and "run.yaml:5" in p.stderr and "rig.spring" in p.stderr
    p = _life_here(capsys, "no_such_program")
    assert p.returncode == 2 and "no such program" in p.stderr


def test_without_a_run_file_life_loads_the_suspension_camdrum_run_drives(tmp_path, capsys):
    """The same default as the bench's plant (DrumPlant): per revolution at 12 km/h, the same heat.

    The run file alone lets the point tire pull the wheel back onto the drum, and dissipates
    four times as much; `camdrum run` frees the wheel to lift, so must `camdrum life`.
    """
    from drive_sim.plant.drum_plant import DrumPlant
    from rig.constants import KMH_PER_DRUM_HZ, SUPPLY_HZ_PER_DRUM_HZ
    from drive_sim.plant_api import Relays

    prog = tmp_path / "p.yaml"
    prog.write_text("name: p\nsteps:\n  - {speed_kmh: 12, rotations: 200}\n")
    p = _life_here(capsys, prog, "--json", tmp_path / "r.json")
    assert p.returncode == 0, p.stderr
    step = json.loads((tmp_path / "r.json").read_text())["steps"][0]
    assert step["steady"] == "periodic" and step["lift_offs"] > 0
    life_j = (step["energy_damper_J"] + step["energy_friction_J"]) / step["revolutions"]

    plant, t_ns, supply_hz = DrumPlant(), 0, 12 / KMH_PER_DRUM_HZ * SUPPLY_HZ_PER_DRUM_HZ
    for n in range(2100):
        t_ns += 10_000_000
        state = plant.step(t_ns, supply_hz, Relays())
        if n == 99:
            e0, rev0 = plant.damper_heat_J, state.drum_revolutions
    plant_j = (plant.damper_heat_J - e0) / (state.drum_revolutions - rev0)
    assert life_j == pytest.approx(plant_j, rel=0.01)


def test_outputs_that_cannot_be_written_are_refused_before_the_simulation(tmp_path, capsys):
    """A file where the plots folder should be, a folder given as the report: exit 2 at once, nothing simulated."""
    from camdrum.cli import main

    taken = tmp_path / "plots"
    taken.write_text("not a folder")
    assert main(["life", "demo", "--plots", str(taken)]) == 2
    out = capsys.readouterr()
    assert "--plots" in out.err and "cannot make this folder" in out.err and out.out == ""
    assert main(["life", "demo", "--json", str(tmp_path)]) == 2
    out = capsys.readouterr()
    assert "--json" in out.err and "cannot write this file" in out.err and out.out == ""
    assert taken.read_text() == "not a folder"
