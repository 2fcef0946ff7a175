"""`camdrum bench plant [--json]`: integrator speed of the plant kernel.

point_steps_per_s: the SPEC quarter car with the point tire; area180_steps_per_s:
the front-fork example with the 180-ray area tire. Each over whole drum
revolutions (bumps included), after a warm-up call that loads the compiled kernel.
The real-time factor is simulated time per wall time at the default step.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

from drive_sim.plant.config import load_run
from drive_sim.plant.simulate import DEFAULT_DT_S, simulate
from plc.bench import print_figures

EXAMPLES = Path(__file__).parent / "examples"


def _speed(run_file: str, seconds: float) -> tuple[float, float]:
    run = load_run(EXAMPLES / run_file)
    simulate(run, 0.01)  # compile / load the cache
    start = time.perf_counter()
    res = simulate(run, seconds, output_rate_hz=run.sensor.rate_hz)
    wall = time.perf_counter() - start
    steps = round(seconds / res.dt_s)
    return steps / wall, seconds / wall


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="camdrum bench plant", description=__doc__)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated time per case [s]")
    args = ap.parse_args(argv)
    point, point_rt = _speed("quarter_car.yaml", args.seconds)
    area, area_rt = _speed("front_fork.yaml", args.seconds / 5)
    figures = {
        "point_steps_per_s": round(point),
        "point_realtime_factor": round(point_rt, 1),
        "area180_steps_per_s": round(area),
        "area180_realtime_factor": round(area_rt, 1),
        "dt_s": DEFAULT_DT_S,
        "targets": {"point_steps_per_s": 200_000, "area180_steps_per_s": 50_000},
    }
    print_figures(figures, args.json)
    return 0
