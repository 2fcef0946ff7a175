"""`camdrum simulate RUN.yaml`: simulate a run, write its time series and plots, print a summary."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from drive_sim.plant.config import load_run
from drive_sim.plant.simulate import COLUMNS, simulate

PLOTS = ("travel", "velocity", "tire_force", "contact")


def butterworth_velocity(t: np.ndarray, x: np.ndarray, cutoff_hz: float, order: int = 2) -> np.ndarray:
    """Travel velocity the way the thesis got it: derivative, then a zero-phase Butterworth low-pass [m/s]."""
    from scipy.signal import butter, filtfilt

    v = np.gradient(x, t)
    fs = 1.0 / float(np.median(np.diff(t)))
    if cutoff_hz >= 0.5 * fs or v.size <= 3 * (order + 1):
        return v
    b, a = butter(order, cutoff_hz / (0.5 * fs))
    return filtfilt(b, a, v)


def _plots(csv_path: Path, out_dir: Path, stem: str, cutoff_hz: float) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = ("t_s", "travel_m", "damper_velocity_m_per_s", "tire_force_N", "contact")
    data = np.loadtxt(csv_path, delimiter=",", skiprows=1, usecols=[COLUMNS.index(n) for n in names], ndmin=2)
    t, travel, v_model, force, contact = data.T
    paths = []
    series = {
        "travel": [(travel * 1000, "travel (compression +)")],
        "velocity": [(butterworth_velocity(t, travel, cutoff_hz), f"Butterworth {cutoff_hz:g} Hz of d(travel)/dt"),
                     (v_model, "model travel velocity")],
        "tire_force": [(force, "tire force from equilibrium")],
        "contact": [(contact, "contact (1) / airborne (0)")],
    }
    units = {"travel": "mm", "velocity": "m/s", "tire_force": "N", "contact": "-"}
    for name in PLOTS:
        fig, ax = plt.subplots(figsize=(9, 3.2))
        for y, label in series[name]:
            ax.plot(t, y, label=label, drawstyle="steps-post" if name == "contact" else "default")
        ax.set_xlabel("time [s]")
        ax.set_ylabel(f"{name.replace('_', ' ')} [{units[name]}]")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
        ax.set_title(f"{stem}: {name.replace('_', ' ')}")
        fig.tight_layout()
        path = out_dir / f"{stem}_{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="camdrum simulate", description=__doc__)
    ap.add_argument("run", type=Path, help="run file (YAML, SPEC §6)")
    ap.add_argument("--duration", type=float, default=3.0, help="simulated time [s] (default 3)")
    ap.add_argument("--out", type=Path, default=None, help="output directory (default camdrum-out/sim_<run name>)")
    ap.add_argument("--dt", type=float, default=None, help="integrator step [s] (default 1e-4)")
    ap.add_argument("--rate", type=float, default=None,
                    help="recorded rate [Hz] (default: the run's sensor rate; 0 = every step)")
    ap.add_argument("--effects", type=str, default=None,
                    help='effects as JSON on top of the run file\'s, e.g. \'{"wheel_lift": {}}\'')
    ap.add_argument("--cutoff", type=float, default=20.0, help="Butterworth cutoff for the velocity plot [Hz]")
    ap.add_argument("--no-plots", action="store_true", help="write only the time series and summary")
    ap.add_argument("--json", action="store_true", help="print the summary as JSON")
    args = ap.parse_args(argv)
    try:
        run = load_run(args.run)
        effects = json.loads(args.effects) if args.effects else None
        out_dir = args.out or Path("camdrum-out") / f"sim_{args.run.stem}"
        out_dir.mkdir(parents=True, exist_ok=True)
        rate = run.sensor.rate_hz if args.rate is None else (args.rate or None)
        csv_path = out_dir / f"{args.run.stem}.csv"
        result = simulate(run, args.duration, dt_s=args.dt, effects=effects, out=csv_path, output_rate_hz=rate)
    except ValueError as exc:  # RunFileError and JSONDecodeError included: file, line and field
        print(f"camdrum simulate: {exc}", file=sys.stderr)
        return 2
    summary = result.summary.as_dict() | {"duration_s": args.duration, "dt_s": result.dt_s,
                                          "csv": str(csv_path)}
    if not args.no_plots:
        summary["plots"] = [str(p) for p in _plots(csv_path, out_dir, args.run.stem, args.cutoff)]
    (out_dir / f"{args.run.stem}_summary.json").write_text(json.dumps(summary, indent=2))
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"{args.run}: {run.rig.type}, {args.duration:g} s at {run.drum.speed_kmh:g} km/h, dt {result.dt_s:g} s")
        print(f"  peak compression {summary['peak_compression_m'] * 1000:8.2f} mm")
        print(f"  peak rebound     {summary['peak_rebound_m'] * 1000:8.2f} mm")
        print(f"  travel used      {summary['travel_used_m'] * 1000:8.2f} mm")
        print(f"  tire force       {summary['min_tire_force_N']:8.1f} .. {summary['peak_tire_force_N']:.1f} N")
        print(f"  airborne         {summary['airborne_s']:8.3f} s")
        print(f"  energy dissipated{summary['energy_dissipated_J']:8.2f} J")
        print(f"  wrote {csv_path}" + (f" and {len(summary.get('plots', []))} plots" if not args.no_plots else ""))
    return 0
