"""`camdrum bench cosim`: the co-simulation figures (docs/cosim.md).

- fmu_steps_per_s: 10 ms plant steps per second of wall time with the suspension exported by
  `camdrum fmu export` (the SPEC quarter car) run through FMPy, the drum at 25 km/h; beside it
  native_stepped_steps_per_s (the same kernel in-process, `DrumPlant(mode="stepped")`) and
  native_tabulated_steps_per_s (the main job's default plant), in the same run;
- snapshot_ms, restore_ms: one snapshot and one restore of the whole bench (the demo program on
  the default suspension plant, untraced) after 10,000 scans at the 10 ms cycle;
- branches_per_s: snapshot → restore → 100 scans, repeated from that state;
- roundtrip_max_travel_error_mm: the largest travel difference per cycle between the native
  stepped plant and its exported FMU behind the same bench, 400 cycles at 25 km/h.
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from drive_sim.plant_api import Relays
from job.harness import Harness
from job.session import Timing
from networks.program_file import TestProgram
from plc.bench import print_figures
from rig.constants import KMH_PER_DRUM_HZ, SUPPLY_HZ_PER_DRUM_HZ

STEP_NS = 10_000_000
SPEED_KMH = 25.0


def _steps_per_s(plant, steps: int) -> float:
    supply = SPEED_KMH / KMH_PER_DRUM_HZ * SUPPLY_HZ_PER_DRUM_HZ
    plant.step(STEP_NS, supply, Relays())          # first step: tables or compilation out of the timing
    t0 = time.perf_counter()
    for k in range(2, steps + 2):
        plant.step(k * STEP_NS, supply, Relays())
    return steps / (time.perf_counter() - t0)


def plant_speed(fmu: Path, run: Path, steps: int) -> dict:
    from drive_sim.plant.drum_plant import DrumPlant
    from drive_sim.plant.fmu_plant import FmuPlant

    fmu_plant = FmuPlant(fmu, run=run)
    try:
        through_fmu = _steps_per_s(fmu_plant, steps)
    finally:
        fmu_plant.close()
    return {"fmu_steps_per_s": round(through_fmu, 1),
            "native_stepped_steps_per_s": round(_steps_per_s(DrumPlant(run, mode="stepped"), steps), 1),
            "native_tabulated_steps_per_s": round(_steps_per_s(DrumPlant(run), steps), 1),
            "plant_step_ms": STEP_NS / 1e6, "speed_kmh": SPEED_KMH}


def snapshots(scans: int, branches: int) -> dict:
    h = Harness.build("demo", trace=False)
    h.step(scans)
    t0 = time.perf_counter()
    snap = h.snapshot()
    snapshot_ms = (time.perf_counter() - t0) * 1e3
    h.step(100)
    t0 = time.perf_counter()
    h.restore(snap)
    restore_ms = (time.perf_counter() - t0) * 1e3
    t0 = time.perf_counter()
    for _ in range(branches):
        branch = h.snapshot()
        h.restore(branch)
        h.step(100)
    branches_per_s = branches / (time.perf_counter() - t0)
    return {"snapshot_ms": round(snapshot_ms, 2), "restore_ms": round(restore_ms, 2),
            "snapshot_objects": snap.state.objects, "scans_before_snapshot": scans,
            "branches_per_s": round(branches_per_s, 2), "branch_scans": 100,
            "bench_plant": type(h.session.plant).__name__}


def roundtrip(fmu: Path, run: Path, cycles: int) -> dict:
    from drive_sim.plant.drum_plant import DrumPlant
    from drive_sim.plant.fmu_plant import FmuPlant

    program = TestProgram(name="roundtrip", steps=[{"speed_kmh": SPEED_KMH, "rotations": 6}])
    travel = {}
    for kind, plant in (("native", DrumPlant(run, mode="stepped")), ("fmu", FmuPlant(fmu, run=run))):
        h = Harness.build(program, plant=plant, trace=False, timing=Timing(cycle_ms=10.0))
        series: list[float] = []
        h.step(cycles, on_cycle_end=lambda b: series.append(b.session.plant.travel_m or 0.0))
        travel[kind] = np.array(series)
        h.session.close()
    error = np.abs(travel["native"] - travel["fmu"]).max() * 1e3
    return {"roundtrip_max_travel_error_mm": float(error),
            "roundtrip_max_travel_mm": round(float(travel["native"].max() * 1e3), 3), "roundtrip_cycles": cycles}


def main(argv: list[str]) -> int:
    from drive_sim.plant.drum_plant import DEFAULT_RUN
    from drive_sim.plant.fmu_export import export

    p = argparse.ArgumentParser(prog="camdrum bench cosim", description=__doc__.split("\n\n")[0])
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    p.add_argument("--quick", action="store_true", help="fewer steps and scans (a smoke run, not the figures)")
    args = p.parse_args(argv)
    steps, scans, branches, cycles = (50, 500, 3, 100) if args.quick else (1000, 10_000, 20, 400)
    with tempfile.TemporaryDirectory() as tmp:
        fmu = export(DEFAULT_RUN, Path(tmp) / "suspension.fmu")
        figures = {**plant_speed(fmu, DEFAULT_RUN, steps), **snapshots(scans, branches),
                   **roundtrip(fmu, DEFAULT_RUN, cycles)}
    print_figures(figures, args.json)
    return 0
