"""`camdrum bench program`: how fast the program runs in virtual time.

- scans_per_s: full scans (29 networks, live Modbus traffic over the in-process
  link, drive and stand-in plant) per second of wall time, on the demo program
  at the default 10 ms cycle, untraced;
- run_10k_rotations_s: wall time of `camdrum run bench_10k` (10,000 rotations
  over the seven speeds, about 5,200 s of drum time) at a 50 ms virtual cycle,
  with the main job's default plant (the suspension on the drum, coupled every
  10 ms), untraced. Target <= 60 s.
"""
from __future__ import annotations

import argparse
import json
import os
import time

from job.run_cli import main as run_main
from job.session import build_session
from plc.bench import print_figures

BENCH_CYCLE_MS = 50.0


def scans_per_s(seconds_plc: float = 30.0) -> dict:
    s = build_session("demo", plant="standin")
    s.start()
    t0, c0 = time.perf_counter(), time.process_time()
    s.run_for(seconds_plc)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"scans": s.cpu.scan_count, "scans_per_s": round(s.cpu.scan_count / wall, 1),
            "scans_per_cpu_s": round(s.cpu.scan_count / cpu, 1),
            "modbus_transactions": s.port.link.stats.transactions}


def run_10k(out_dir: str) -> dict:
    summary_path = os.path.join(out_dir, "bench_10k.json")
    t0, c0 = time.perf_counter(), time.process_time()
    code = run_main(["bench_10k", "--cycle-ms", str(BENCH_CYCLE_MS), "--no-trace", "-q", "--json", summary_path])
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    with open(summary_path) as f:
        summary = json.load(f)
    return {"run_10k_rotations_s": round(wall, 2), "run_10k_cpu_s": round(cpu, 2), "exit_code": code,
            "rotations": summary["rotations"], "plc_time_s": summary["plc_time_s"],
            "realtime_factor": round(summary["plc_time_s"] / wall, 1), "cycle_ms": BENCH_CYCLE_MS,
            "plant": (summary.get("plant") or {}).get("kind")}


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="camdrum bench program", description=__doc__.split("\n\n")[0])
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    p.add_argument("--out", default="camdrum-out", help="folder for the 10k run's summary")
    p.add_argument("--quick", action="store_true", help="scans_per_s only")
    args = p.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    figures = scans_per_s()
    if not args.quick:
        import contextlib
        import io

        with contextlib.redirect_stdout(io.StringIO()):
            figures.update(run_10k(args.out))
    print_figures(figures, args.json)
    return 0
