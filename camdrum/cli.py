"""The `camdrum` command: a thin dispatcher.

Each subcommand lives in the package that owns it and is imported only when
called, so `camdrum drive` does not pay for numba or the plant models.
A subcommand entry is ``"module:function"``; the function takes the remaining
argv (a list of str) and returns an exit code.
"""
from __future__ import annotations

import importlib
import os
import sys

COMMANDS: dict[str, tuple[str, str]] = {
    "run": ("job.run_cli:main", "run the bench program against the emulated (or a real) drive and plant"),
    "drive": ("drive_sim.cli:main", "serve the emulated NFO Sinus drive as a Modbus RTU slave"),
    "probe": ("job.probe:main", "commissioning check: read a drive profile off the real drive and say what it contradicts"),
    "simulate": ("drive_sim.plant.cli:main", "simulate a suspension run on the drum from a run YAML"),
    "validate": ("discovery.cli:main", "compare measured data with the simulation and find what it misses"),
    "hmi": ("hmi.server:main", "serve the technician's HMI in the browser"),
    "replay": ("hmi.replay_server:main", "step through a recorded trace scan by scan, network by network"),
    "opcua": ("plc.comm.trust:main", "the OPC UA door's trust list: list refused client certificates, trust them"),
    "trace": ("plc.trace_cli:main", "what a trace holds; export chosen tags to Parquet for pandas or polars"),
    "life": ("life.cli:main", "a whole test program on the suspension model, from its periodic steady state"),
    "sweep": ("life.sweep:main", "life (or a short run) over many configurations on Dask; results to Parquet"),
    "fmu": ("drive_sim.plant.fmu_cli:main", "the plant as an FMI co-simulation FMU (export), and FMUs checked for --plant fmu:"),
}

BENCHES: dict[str, tuple[str, str]] = {
    "runtime": ("camdrum.cli:runtime_bench", "how fast the scan is, traced and untraced, how steady in real time; the trace's size"),
    "drive": ("camdrum.cli:drive_bench", "the emulated drive over a pty pair and behind a USB-like relay; how fast a drive that stops by itself is noticed"),
    "program": ("job.bench:main", "how fast the bench program runs in virtual time (scans/s, 10k rotations)"),
    "plant": ("drive_sim.plant.bench:main", "the plant kernel's integrator speed (point and area tires)"),
    "discovery": ("discovery.bench:main", "discovery's hidden-effect suite and the independent suite: correct or not"),
    "comm": ("plc.comm.bench:main", "S7 and OPC UA round trips, subscription latency, the scan's cost with both doors busy"),
    "life": ("life.bench:main", "a whole life test's wall time and the steady-state shortcut's honesty"),
    "sweep": ("life.sweep_bench:main", "sweep configurations per second on one and on two local Dask workers"),
    "hmi": ("hmi.bench:main", "what the panel's other users feel during a login attack and a log flood"),
    "peers": ("plc.ladder.peers.bench:main", "the peer program on our ladder runtime, pyrung and awlsim: µs per scan, disagreements"),
    "cosim": ("job.cosim_bench:main", "FMU plant steps/s beside the native plant's, snapshot/restore time, branches/s, round-trip error"),
}

COMMANDS["bench"] = ("camdrum.cli:bench", "benchmarks: " + ", ".join(BENCHES) + " (`camdrum bench` lists them)")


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


def _bench_list() -> str:
    lines = ["usage: camdrum bench NAME [--json] [OPTIONS...]", "", "benchmarks:"]
    lines += [f"  {name:<10} {help_}" for name, (_, help_) in BENCHES.items()]
    lines += ["", "`camdrum bench NAME --help` for a benchmark's options."]
    return "\n".join(lines)


def drive_bench(argv: list[str]) -> int:
    """`camdrum bench drive`: the emulated drive's line figures, with the program's supervision_detect_ms
    (job.supervision_bench), which needs the program and so cannot live in drive_sim."""
    from drive_sim.bench import main as drive_main
    from job.supervision_bench import measure as supervision_figures

    return drive_main(argv, extra=supervision_figures)


def bench(argv: list[str]) -> int:
    """`camdrum bench` lists every benchmark (exit 0); `camdrum bench NAME ...` runs one; an unknown one is exit 2."""
    if not argv or argv[0] in ("-h", "--help"):
        print(_bench_list())
        return 0
    if argv[0] not in BENCHES:
        print(f"camdrum bench: unknown benchmark {argv[0]!r} (one of: {', '.join(BENCHES)})", file=sys.stderr)
        return 2
    return _call(BENCHES[argv[0]][0], argv[1:])


def main(argv: list[str] | None = None) -> int:
    """`camdrum ...`; with `argv` None (the console script, `python -m camdrum.cli`) it is the process's
    own command, and may end the process itself (`_end_process`)."""
    rc = _dispatch(sys.argv[1:] if argv is None else argv)
    if argv is None:
        _end_process(rc)
    return rc


def _dispatch(argv: list[str]) -> int:
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage())
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"camdrum: unknown command {name!r}\n\n{_usage()}", file=sys.stderr)
        return 2
    return _call(COMMANDS[name][0], rest)


def _end_process(rc: int) -> None:
    """An FMU made by PythonFMU runs inside this interpreter, and its library can corrupt the heap while
    Python finalises ("corrupted double-linked list", SIGABRT, after every output is written: upstream
    NTNU-IHB/PythonFMU#228). When one has run (its `pythonfmu` package is loaded), the process ends here,
    its outputs flushed, without the finalisation: every file is already closed by the command."""
    if "pythonfmu" in sys.modules or "pythonfmu3" in sys.modules:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(rc)


if __name__ == "__main__":
    sys.exit(main())
