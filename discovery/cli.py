"""`camdrum validate`: compare measured data with the simulation and find what it misses.

    camdrum validate DATA.csv [MORE.csv ...] [--run RUN.yaml] --json REPORT.json
                     [--plots DIR] [--report REPORT.md]

With `--run`, the CSVs are suspension runs of the rig the run file describes.
Without it, recordings with force and displacement columns are damper dyno files.
Progress goes to stderr; the exit code is 0 on success, 2 on bad input.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from . import dyno, dyno_report, report
from .conditions import find_sidecar
from .io import DataError, read_recording
from .results import to_json


def _progress(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="camdrum validate", description=__doc__.split("\n\n")[0])
    p.add_argument("data", nargs="+", help="measured CSV files")
    p.add_argument("--run", help="run YAML (SPEC §6) describing the rig, drum and cams of suspension runs")
    p.add_argument("--json", required=True, help="write the JSON report here")
    p.add_argument("--plots", help="directory for PNG plots")
    p.add_argument("--report", help="write a markdown report here")
    p.add_argument("--conditions", help="sidecar YAML of test conditions per file (default: conditions.yaml "
                                        "beside the recordings; file names are the fallback)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return p


def main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    say = (lambda m: None) if args.quiet else _progress
    try:
        if args.run:
            result, md = _validate_run(args, say)
        else:
            result, md = _validate_dyno(args, say)
    except ValueError as exc:  # DataError and the run loader's errors name file, line and field
        print(f"camdrum validate: {exc}", file=sys.stderr)
        return 2
    Path(args.json).write_text(json.dumps(to_json(result), indent=2))
    if args.report:
        Path(args.report).write_text(md)
    say(f"verdict: {result.verdict}" + (f" ({result.findings[0].effect})" if result.findings else ""))
    return 0


def _validate_dyno(args, say) -> tuple[dyno.DynoReport, str]:
    sidecar, where = find_sidecar(args.data, args.conditions)
    if where:
        say(f"test conditions from {where}")
    for p in args.data:
        rec = read_recording(p, sidecar=sidecar)
        if rec.kind != "dyno":
            raise DataError(p, "no --run given and the file has no force and displacement columns; "
                               "a suspension run needs --run RUN.yaml", 1)
    result = dyno.analyse(args.data, progress=say, sidecar=sidecar)
    images = dyno_report.plots(result, args.plots) if args.plots else []
    md = dyno_report.markdown(result, images, rel_to=Path(args.report).parent if args.report else None)
    return result, md


def _validate_run(args, say) -> tuple[report.RunReport, str]:
    result = report.validate_files(args.data, args.run, progress=say)
    images = report.plots(result, args.plots) if args.plots else []
    md = report.markdown(result, images, rel_to=Path(args.report).parent if args.report else None)
    return result, md
