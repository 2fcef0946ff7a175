"""`camdrum life PROGRAM --run RUN.yaml`: a whole test program on the suspension model, in seconds."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from drive_sim.plant.config import RunConfig, load_run
from drive_sim.plant.drum_plant import DEFAULT_EFFECTS, DEFAULT_RUN
from life.mechanics import LifeError
from life.settings import load_settings
from networks.program_file import load_program
from plc.errors import ConfigError


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="camdrum life", description=__doc__.split(":", 1)[1].strip())
    p.add_argument("program", help="test program: a YAML file or a shipped name (front_fork, cyclic_multispeed, ...)")
    p.add_argument("--run", default=None,
                   help="run file of the suspension (default: the suspension `camdrum run` drives, the SPEC "
                        "quarter car with its wheel free to lift off the drum)")
    p.add_argument("--settings", default=None, help="life settings YAML: S–N curves, cooling, limits, tolerances")
    p.add_argument("--json", metavar="FILE", help="write the full report (histograms, rainflow, curve) as JSON")
    p.add_argument("--plots", metavar="DIR", help="write the plots (PNG) into this folder")
    p.add_argument("--durability", metavar="FILE.yaml", default=None,
                   help="S–N curves, mean-stress correction, gate and bins per channel: damage, DEL, life in "
                        "repeats, level crossings and rainflow matrices in the report")
    p.add_argument("--export", metavar="DIR", default=None,
                   help="write cycles and matrices (CSV, and Parquet with pyarrow; needs --durability) and each "
                        "step's periodic time history (CSV with a header) into this folder")
    p.add_argument("--full", action="store_true", help="simulate every revolution (no steady-state shortcut)")
    p.add_argument("--compare", action="store_true",
                   help="also simulate in full and print the shortcut's measured differences")
    return p


def default_run() -> RunConfig:
    """What `camdrum run`'s plant drives when given no run file: the SPEC quarter car, wheel free to lift.

    The example file alone lets its point tire pull the wheel onto the drum behind a cam,
    which no real tire does; it dissipates about four times the heat at 12 km/h.
    """
    run = load_run(DEFAULT_RUN)
    return run.model_copy(update={"effects": run.effects.merged(DEFAULT_EFFECTS)})


def _check_outputs(json_file: str | None, plots: str | None) -> str | None:
    """Why the report or the plots could not be written, found before the simulation runs; None if they can."""
    if plots:
        try:
            Path(plots).mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            return f"--plots {plots}: cannot make this folder ({exc.strerror or exc})"
    if json_file:
        target = Path(json_file)
        existed = target.exists()
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            with open(target, "a"):
                pass
        except OSError as exc:
            return f"--json {json_file}: cannot write this file ({exc.strerror or exc})"
        if not existed:
            target.unlink()
    return None


def _export(result, dfile, folder: Path) -> list[Path]:
    from life.durability import export, export_histories

    def label(s) -> str:
        return f"p{s.planned.cycle}s{s.planned.step}" if s.planned.step else "stop"

    paths = []
    if dfile is not None:
        paths += export(result.total, [(label(s), s.tally) for s in result.steps], dfile, folder)
    dt = result.settings.dt_s
    paths += export_histories([(label(s), s.planned.speed_kmh, s.repeated_revolutions // max(s.period, 1) + 1,
                                s.block_channels, dt) for s in result.steps], folder)
    return paths


def main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    if (problem := _check_outputs(args.json, args.plots)) is not None:
        print(f"camdrum life: {problem}", file=sys.stderr)
        return 2
    try:
        program = load_program(args.program)
        run = load_run(args.run) if args.run else default_run()
        settings = load_settings(args.settings)
        from life.durability import load_durability

        dfile = load_durability(args.durability) if args.durability else None
        from life.report import ensemble_report, format_report, honesty, life_report
        from life.steady import run_ensemble, run_life

        if settings.ensemble.members:  # every step tested for its regime from nudged entry states
            ens = run_ensemble(run, program, settings, shortcut=not args.full)
            result, report = ens.nominal, ensemble_report(ens)
        else:
            result = run_life(run, program, settings, shortcut=not args.full)
            report = life_report(result)
        check = honesty(run, program, settings) if args.compare else None
    except (ConfigError, LifeError) as exc:
        print(f"camdrum life: {exc}", file=sys.stderr)
        return 2
    report["run"] = args.run or f"{DEFAULT_RUN} with effects.wheel_lift (camdrum run's default plant)"
    if dfile is not None:
        from life.durability import durability_report

        report["durability"] = durability_report(result.total, [s.tally for s in result.steps], dfile)
    print(format_report(report))
    if check is not None:
        report["honesty"] = check
        print(f"\nshortcut vs full simulation: damage {check['damage_error'] * 100:.3g} %, "
              f"peak travel {check['peak_travel_error_mm']:.3g} mm, temperature {check['temperature_error_c']:.3g} °C "
              f"({'within' if check['goals_met'] else 'OUTSIDE'} the goals 1 %, 0.1 mm, 0.5 °C); "
              f"{check['life_wall_s']:.2f} s against {check['full_wall_s']:.2f} s")
    try:  # the report first: it holds everything the plots show
        if args.json:
            Path(args.json).write_text(json.dumps(report, indent=1))
        if args.export:
            paths = _export(result, dfile, Path(args.export))
            print(f"export: {len(paths)} files in {args.export}")
        if args.plots:
            from life.plots import write_plots

            paths = write_plots(result, report, Path(args.plots))
            print(f"plots: {', '.join(str(p) for p in paths)}")
    except OSError as exc:
        print(f"camdrum life: cannot write {exc.filename}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    return 0
