"""`camdrum fmu`: the plant as an FMU, and FMUs checked for the bench.

- `camdrum fmu export RUN.yaml -o suspension.fmu`: the run's suspension as an FMI 2.0
  co-simulation FMU (PythonFMU), checked by FMPy's validation before it is reported written;
- `camdrum fmu check MODEL.fmu [--fmu-map MAP.yaml]`: what `camdrum run --plant fmu:` checks at
  load (FMI version, co-simulation, the mapped variables' causality and units), plus FMPy's
  validation; exit 1 with each problem named.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from drive_sim.plant.config import RunFileError


def _missing(exc: ImportError) -> int:
    print(f"camdrum fmu: {exc.name or exc} is not installed: pip install '.[fmu]' (FMPy and PythonFMU)",
          file=sys.stderr)
    return 2


def export_main(args: argparse.Namespace) -> int:
    try:
        from fmpy.validation import validate_fmu

        from drive_sim.plant.fmu_export import export
    except ImportError as exc:
        return _missing(exc)
    try:
        out = export(args.run, args.out)
    except (RunFileError, OSError) as exc:
        print(f"camdrum fmu export: {exc}", file=sys.stderr)
        return 2
    problems = validate_fmu(str(out))
    for problem in problems:
        print(f"camdrum fmu export: FMPy's validation: {problem}", file=sys.stderr)
    if problems:
        return 1
    print(f"{out}: FMI 2.0 co-simulation FMU of {args.run} (FMPy's validation: no problems)")
    return 0


def check_main(args: argparse.Namespace) -> int:
    try:
        from fmpy.validation import validate_fmu

        from drive_sim.plant.fmu_plant import EXPORTED_MAP, FmuError, FmuMapError, check_fmu, load_map
    except ImportError as exc:
        return _missing(exc)
    try:
        fmu_map = load_map(args.fmu_map) if args.fmu_map else EXPORTED_MAP
        md, found = check_fmu(args.fmu, fmu_map)
    except (FmuError, FmuMapError) as exc:
        print(f"camdrum fmu check: {exc}", file=sys.stderr)
        return 1
    problems = validate_fmu(str(args.fmu))
    for problem in problems:
        print(f"camdrum fmu check: FMPy's validation: {problem}", file=sys.stderr)
    step = md.defaultExperiment.stepSize if md.defaultExperiment else None
    print(f"{Path(args.fmu).name}: FMI {md.fmiVersion} co-simulation, model {md.modelName!r}; "
          f"mapped: {', '.join(sorted(found))}; default step: {step or 'none (the PLC cycle)'}")
    return 1 if problems else 0


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="camdrum fmu", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="what", required=True)
    e = sub.add_parser("export", help="the run's suspension as an FMI 2.0 co-simulation FMU")
    e.add_argument("run", help="run file (YAML): the rig, its tire and the drum's cams")
    e.add_argument("-o", "--out", default="suspension.fmu", help="the FMU to write (default suspension.fmu)")
    c = sub.add_parser("check", help="check an FMU as `camdrum run --plant fmu:` would load it")
    c.add_argument("fmu", help="the FMU file")
    c.add_argument("--fmu-map", help="the map (YAML); default: the variables of `camdrum fmu export`")
    args = p.parse_args(argv)
    return export_main(args) if args.what == "export" else check_main(args)
