"""The plant as an FMU and an FMU as the plant: export, FMPy's validation, the round trip, the checks at load.

Peers: FMPy's own validator (`fmpy.validation.validate_fmu`) judges the exported FMU; FMPy's own
master (`fmpy.simulate_fmu`) drives it and is compared with the project's `simulate()`; the
native plant run on the same bench is the reference of the round trip through `--plant fmu:`.
"""
from __future__ import annotations

import json
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy", reason="FMPy (the test extra) runs the FMUs")
pytest.importorskip("pythonfmu", reason="PythonFMU (the test extra) builds the FMUs")

from fmpy.validation import validate_fmu  # noqa: E402

from drive_sim.plant.config import load_run  # noqa: E402
from drive_sim.plant.drum_plant import DrumPlant  # noqa: E402
from drive_sim.plant.fmu_export import export  # noqa: E402
from drive_sim.plant.fmu_plant import FmuError, FmuMap, FmuMapError, FmuPlant, check_fmu, load_map  # noqa: E402
from drive_sim.plant.simulate import simulate  # noqa: E402
from job.harness import Harness  # noqa: E402
from job.session import Timing  # noqa: E402
from networks.program_file import TestProgram  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
RUN = REPO / "drive_sim" / "plant" / "examples" / "quarter_car.yaml"
PROGRAM = TestProgram(name="roundtrip", steps=[{"speed_kmh": 25.0, "rotations": 6}])
TRAVEL_TOLERANCE_MM = 1e-6
"""The round trip's stated tolerance (docs/cosim.md): the FMU runs the same kernel, so it is float noise at most."""


@pytest.fixture(scope="module")
def fmu(tmp_path_factory) -> Path:
    return export(RUN, tmp_path_factory.mktemp("fmu") / "suspension.fmu")


def test_fmpy_validates_the_exported_fmu(fmu):
    assert validate_fmu(str(fmu)) == []
    md = fmpy.read_model_description(str(fmu))
    assert md.fmiVersion == "2.0" and md.coSimulation is not None and md.coSimulation.canGetAndSetFMUstate
    units = {v.name: v.unit for v in md.modelVariables if v.causality in ("input", "output")}
    assert units == {"drum_speed": "rad/s", "drum_angle": "rad", "travel": "m", "tire_force": "N",
                     "tire_fx": "N", "damper_power": "W"}
    assert md.defaultExperiment.stepSize == "0.01" or float(md.defaultExperiment.stepSize) == 0.01


def test_fmpys_master_driving_the_fmu_agrees_with_simulate(fmu):
    """FMPy's own co-simulation master, the drum turning at a constant 25 km/h, against the project's simulate()."""
    run = load_run(RUN)
    speed_kmh = 25.0
    omega = speed_kmh / 3.6 / run.drum.radius_m
    t = np.arange(0.0, 1.2, 0.01)
    signals = np.array(list(zip(t, np.full_like(t, omega), omega * t)),
                       dtype=[("time", float), ("drum_speed", float), ("drum_angle", float)])
    result = fmpy.simulate_fmu(str(fmu), stop_time=1.0, output_interval=0.01, input=signals,
                               output=["travel"], fmi_type="CoSimulation")
    ref = simulate(run.model_copy(update={"drum": run.drum.model_copy(update={"speed_kmh": speed_kmh})}), 1.0)
    # The FMU reports the last kernel step before each communication point (0.1 ms earlier).
    expected = np.interp(result["time"][1:] - 1e-4, ref.t, ref.travel)
    assert np.abs(ref.travel).max() > 5e-3                      # the cams moved it
    assert np.abs(result["travel"][1:] - expected).max() < 1e-6


def _bench(plant, cycles: int):
    h = Harness.build(PROGRAM, plant=plant, timing=Timing(cycle_ms=10.0))
    travel: list[float] = []
    h.step(cycles, on_cycle_end=lambda b: travel.append(b.session.plant.travel_m or 0.0))
    return h, np.array(travel)


def test_the_round_trip_reproduces_the_native_plant(fmu):
    native, native_travel = _bench(DrumPlant(RUN, mode="stepped"), 300)
    through, fmu_travel = _bench(FmuPlant(fmu, run=RUN), 300)
    assert native.read("Rotations_Since_Reset") >= 1                     # the drum went round
    assert native_travel.max() > 5e-3                                    # the cams moved the suspension
    assert np.abs(native_travel - fmu_travel).max() * 1e3 <= TRAVEL_TOLERANCE_MM
    # What the PLC saw (HSC, thermocouples, the drive's current through Modbus): the same trace.
    assert through.trace_records[1:] == native.trace_records[1:]
    through.session.close()


def test_a_snapshot_of_a_bench_on_an_fmu_restores_the_fmu_too(fmu):
    h = Harness.build(PROGRAM, plant=FmuPlant(fmu, run=RUN), timing=Timing(cycle_ms=10.0))
    h.step(150)
    snap = h.snapshot()
    h.step(100)
    first = [dict(r) for r in h.trace_records[snap.trace_position:]]
    travel = h.session.plant.travel_m
    h.restore(snap)
    h.step(100)
    assert h.trace_records[snap.trace_position:] == first
    assert h.session.plant.travel_m == travel
    h.session.close()


def _rewritten(fmu: Path, out: Path, old: str, new: str) -> Path:
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = data.decode().replace(old, new, 1).encode()
            dst.writestr(item, data)
    return out


@pytest.mark.parametrize("mapping, message", [
    ({"inputs": {"drum_speed": "omega"}}, r"variable 'omega' \(map inputs.drum_speed\): the FMU has no such "
                                          r"variable; its inputs: drum_angle, drum_speed"),
    ({"inputs": {"drum_speed": "travel"}}, r"'travel' \(map inputs.drum_speed\): causality is output, expected input"),
    ({"inputs": {"drum_angle": "drum_angle"}, "outputs": {"damper_power": "travel"}},
     r"'travel' \(map outputs.damper_power\): unit 'm', expected 'W'"),
    ({"inputs": {"drum_angle": "drum_angle"}, "outputs": {"travel": "state.carry_ns"}}, r"is Integer, expected a real"),
    ({"outputs": {"travel": "travel"}}, r"the map gives the FMU no input"),
])
def test_a_map_that_does_not_fit_the_fmu_names_the_variable(fmu, mapping, message):
    with pytest.raises(FmuError, match=message):
        check_fmu(fmu, FmuMap.model_validate(mapping))


def test_an_fmu_of_the_wrong_kind_is_refused(fmu, tmp_path):
    no_cs = _rewritten(fmu, tmp_path / "me.fmu", "<CoSimulation needsExecutionTool", "<ModelExchange needsExecutionTool")
    no_cs = _rewritten(no_cs, tmp_path / "me2.fmu", 'canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" ', "")
    with pytest.raises(FmuError, match="no co-simulation interface"):
        check_fmu(no_cs, FmuMap.model_validate({"inputs": {"drum_speed": "drum_speed"}}))
    old = _rewritten(fmu, tmp_path / "old.fmu", 'fmiVersion="2.0"', 'fmiVersion="1.0"')
    with pytest.raises(FmuError, match="old.fmu"):
        check_fmu(old, FmuMap())
    with pytest.raises(FmuError, match="no such FMU file"):
        check_fmu(tmp_path / "missing.fmu", FmuMap())
    (tmp_path / "junk.fmu").write_text("not a zip")
    with pytest.raises(FmuError, match="junk.fmu: not a readable FMU"):
        check_fmu(tmp_path / "junk.fmu", FmuMap())


def test_a_bad_map_file_names_its_line_and_field(tmp_path):
    bad = tmp_path / "map.yaml"
    bad.write_text("inputs:\n  drum_speed: omega\n  drum_sped: theta\n")
    with pytest.raises(FmuMapError, match=r"map.yaml:3.*inputs.drum_sped.*unknown field"):
        load_map(bad)
    good = tmp_path / "good.yaml"
    good.write_text("inputs: {drum_speed: omega}\noutputs: {travel: u}\nstep_ms: 5\n")
    assert load_map(good).step_ms == 5


def test_camdrum_run_on_an_fmu(fmu, tmp_path, monkeypatch):
    from job.run_cli import main

    monkeypatch.chdir(tmp_path)
    shutil.copy(fmu, tmp_path / "suspension.fmu")
    # Cut short by --timeout (exit 1: not completed), the drum turning on the FMU's suspension.
    assert main(["--plant", "fmu:suspension.fmu", "--timeout", "2", "--json", "s.json", "--quiet"]) == 1
    summary = json.loads((tmp_path / "s.json").read_text())
    assert summary["ended_by"] == "timeout" and summary["plant"]["kind"] == "FmuPlant"
    assert summary["steps"] and summary["steps"][0]["speed_kmh_reached"] > 0
    (tmp_path / "map.yaml").write_text("inputs: {drum_speed: omega}\n")
    assert main(["--plant", "fmu:suspension.fmu", "--fmu-map", "map.yaml", "--quiet"]) == 2
    assert main(["--plant", "standin", "--fmu-map", "map.yaml", "--quiet"]) == 2


def test_the_panel_runs_on_an_fmu_plant(fmu, tmp_path, monkeypatch):
    """`camdrum hmi --plant fmu:...`: the panel's PLC turns the drum on the FMU's suspension, in real
    time over the pty pair, and its thermocouple reads the FMU's damper temperature."""
    from drive_sim.plant.fmu_plant import FmuPlant
    from hmi.server import _link, _parser, main

    monkeypatch.chdir(tmp_path)
    args = _parser().parse_args(["--plant", f"fmu:{fmu}", "--state", str(tmp_path / "state")])
    link, _, _ = _link(args, None)
    session = link.session
    try:
        assert isinstance(session.plant, FmuPlant)
        session.start()
        session.run_for(0.3)
        assert session.cpu.mode == "RUN" and session.plant._fmu_time > 0.25
    finally:
        session.close()
    (tmp_path / "map.yaml").write_text("inputs: {drum_speed: omega}\n")
    assert main(["--plant", f"fmu:{fmu}", "--fmu-map", "map.yaml"]) == 2      # a map naming no such variable
    assert main(["--plant", "standin", "--fmu-map", "map.yaml"]) == 2
