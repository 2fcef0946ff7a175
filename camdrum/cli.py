"""The `camdrum` command: a thin dispatcher.

Each subcommand lives in the package that owns it and is imported only when
called, so `camdrum drive` does not pay for numba or the plant models.
A subcommand entry is ``"module:function"``; the function takes the remaining
argv (a list of str) and returns an exit code.
"""
from __future__ import annotations

import importlib
import sys

COMMANDS: dict[str, tuple[str, str]] = {
    "run": ("job.run_cli:main", "run the bench program against the emulated (or a real) drive and plant"),
    "drive": ("drive_sim.cli:main", "serve the emulated NFO Sinus drive as a Modbus RTU slave"),
    "probe": ("job.probe:main", "commissioning check: read a drive profile off the real drive and say what it contradicts"),
    "simulate": ("drive_sim.plant.cli:main", "simulate a suspension run on the drum from a run YAML"),
    "validate": ("discovery.cli:main", "compare measured data with the simulation and find what it misses"),
    "hmi": ("hmi.server:main", "serve the technician's HMI in the browser"),
    "replay": ("hmi.replay_server:main", "step through a recorded trace scan by scan, network by network"),
    "trace": ("plc.trace_cli:main", "what a trace holds; export chosen tags to Parquet for pandas or polars"),
    "life": ("life.cli:main", "a whole test program on the suspension model, from its periodic steady state"),
    "sweep": ("life.sweep:main", "life (or a short run) over many configurations on Dask; results to Parquet"),
}

BENCHES: dict[str, str] = {
    "runtime": "camdrum.cli:runtime_bench",
    "drive": "drive_sim.bench:main",
    "program": "job.bench:main",
    "plant": "drive_sim.plant.bench:main",
    "discovery": "discovery.bench:main",
    "comm": "plc.comm.bench:main",
    "life": "life.bench:main",
    "sweep": "life.sweep_bench:main",
    "hmi": "hmi.bench:main",
    "peers": "plc.ladder.peers.bench:main",
}

COMMANDS["bench"] = ("camdrum.cli:bench", "benchmarks: " + ", ".join(BENCHES))


def _call(target: str, argv: list[str]) -> int:
    module_name, func_name = target.split(":")
    func = getattr(importlib.import_module(module_name), func_name)
    return int(func(argv) or 0)


def _usage() -> str:
    lines = ["usage: camdrum COMMAND [ARGS...]", "", "commands:"]
    lines += [f"  {name:<10} {help_}" for name, (_, help_) in COMMANDS.items()]
    lines += ["", "`camdrum COMMAND --help` for a command's options."]
    return "\n".join(lines)


def runtime_bench(argv: list[str]) -> int:
    """`camdrum bench runtime`: the scan's figures (plc) with the trace's (hmi.replay_bench)."""
    from hmi.replay_bench import measure as trace_figures
    from plc.bench import main as runtime_main

    return runtime_main(argv, extra=trace_figures)


def bench(argv: list[str]) -> int:
    if not argv or argv[0] in ("-h", "--help") or argv[0] not in BENCHES:
        print(f"usage: camdrum bench {{{','.join(BENCHES)}}} [--json]", file=sys.stderr)
        return 0 if argv and argv[0] in ("-h", "--help") else 2
    return _call(BENCHES[argv[0]], argv[1:])


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage())
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"camdrum: unknown command {name!r}\n\n{_usage()}", file=sys.stderr)
        return 2
    return _call(COMMANDS[name][0], rest)


if __name__ == "__main__":
    sys.exit(main())
