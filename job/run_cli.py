"""`camdrum run`: the soft-PLC running the Cam Drum program against a drive and a plant.

Four wirings (`job.session.Wiring`):
- embedded (default): the emulated drive and the plant in-process, Modbus RTU
  frames over the in-process link, all in virtual time (deterministic, many
  times faster than real time);
- ``--s7`` / ``--opcua``: the same, paced by the real clock, for the clients that watch it;
- ``--realtime``: the frames over a linked pty pair to the drive emulator's RTU server
  in a thread, in real time;
- ``--port DEV --profile NAME``: a real drive on a serial port, in real time, with
  the drum's revolutions from ``--rotations`` (a Modbus I/O module, or an
  estimate from the drive's output frequency).

A test program runs with scripted HMI actions (by default: initialise, select
program control, start), progress goes to stderr and a summary to stdout
(``--json FILE`` for a machine-readable copy). The trace is a compact trace directory
(``--trace NAME.jsonl`` for JSON Lines), bounded by ``--trace-max`` / ``--trace-keep``.
The library under it is `job.session`.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Self

from job.rotation_source import SPEC_HELP
from job.session import (
    PLANTS,
    DriveOptions,
    Timing,
    Wiring,
    build_session,
    estimate_duration_s,
    make_plant,
)
from networks.actions import ActionError, load_actions, parse_at
from networks.program import tags_path
from networks.program_file import ProgramFileError, load_program
from plc.comm import cli as comm_cli
from plc.errors import PLCError
from plc.tags import TagTable
from plc.trace import (
    GuardedWriter,
    check_writer,
    format_kept,
    open_writer,
    parse_duration,
    parse_size,
)
from plc.trace_segments import is_compact_trace
from rig.yamlconfig import ConfigError as DriveConfigError

WIRING_TEXT = {Wiring.EMBEDDED: "virtual time", Wiring.PACED: "real time, for the communication doors",
               Wiring.PTY: "real time over a pty pair", Wiring.PORT: "real drive"}


@dataclass(frozen=True)
class TraceOptions:
    """What the trace options ask for: where (a compact trace directory, or ``.jsonl``), how much, or none."""

    path: str | None = None
    """None: camdrum-out/trace."""
    max_size: str | None = None
    keep: str | None = None
    off: bool = False

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> TraceOptions:
        return cls(args.trace, args.trace_max, args.trace_keep, args.no_trace)


def wiring_of(args: argparse.Namespace) -> Wiring:
    """The wiring the options ask for: a real drive, a pty pair, the doors' clients (real time), or embedded."""
    if args.port:
        return Wiring.PORT
    if args.realtime:
        return Wiring.PTY
    return Wiring.PACED if comm_cli.requested(args) else Wiring.EMBEDDED


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="camdrum run", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="Actions: --at 't=5s:press Start' | 't=250ms:set Count_Limit=500' | "
                                       "'n=120:press Stop' (n = HSC1 revolutions) | 't=40s:thermocouple TC1=65' | "
                                       "'t=50s:break TC2 for 5s' | 't=60s:silence drive for 3s' | 't=70s:cut cable for 2s' "
                                       "| 't=80s:restore TC2|drive|cable'. "
                                       "Given actions replace the default initialise / program / start.")
    p.add_argument("program", nargs="?", default="demo",
                   help="test program: a YAML file or a shipped name (demo, front_fork, cyclic_multispeed, bench_10k)")
    p.add_argument("--profile", default="nfo-sinus", help="drive register profile (name or YAML path)")
    p.add_argument("--plant", default="suspension", metavar="{" + ",".join(PLANTS) + ",fmu:MODEL.fmu}",
                   help="what turns behind the emulated drive: the suspension-on-drum model (default), the stand-in, "
                        "or the drum with an FMI 2.0/3.0 co-simulation FMU's suspension (docs/cosim.md)")
    p.add_argument("--fmu-map", metavar="MAP.yaml",
                   help="with --plant fmu:: which FMU variables take the drum's speed, angle and road height and give "
                        "travel, forces and damper temperature (default: the variables of `camdrum fmu export`)")
    p.add_argument("--realtime", action="store_true", help="real time over a linked pty pair")
    p.add_argument("--port", help="a real drive on this serial device (real time only)")
    p.add_argument("--emulated-drive", action="store_true",
                   help="the drive on --port is the emulator (`camdrum drive`): allow the profile's emulator_only fields")
    p.add_argument("--rotations", metavar="SOURCE",
                   help=f"what feeds HSC1: {SPEC_HELP}; default plant, or none with --port")
    p.add_argument("--cycle-ms", type=float, default=10.0, help="PLC cycle time [ms] (virtual, or the minimum in real time)")
    p.add_argument("--plant-step-ms", type=float, default=None,
                   help="drive/plant coupling step [ms] (default: one cycle for the stand-in, 10 ms for the suspension)")
    p.add_argument("--timeout", type=float, default=None, help="give up after this much PLC time [s]")
    p.add_argument("--json", metavar="FILE", help="write the summary as JSON")
    p.add_argument("--trace", metavar="PATH", help="trace: a compact trace directory (default camdrum-out/trace), "
                                                    "or a JSON Lines file if PATH ends in .jsonl")
    p.add_argument("--trace-max", metavar="SIZE", help="keep at most this much trace (e.g. 2G); oldest segments go first")
    p.add_argument("--trace-keep", metavar="DURATION", help="keep only this much of the latest running (e.g. 12h, 2d)")
    p.add_argument("--no-trace", action="store_true", help="do not write a trace")
    p.add_argument("--actions", metavar="FILE", help="scripted HMI actions (YAML)")
    p.add_argument("--at", action="append", default=[], metavar="WHEN:WHAT", help="one scripted action")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    comm_cli.add_arguments(p)
    return p


def format_ending(summary: dict) -> str:
    """What ended the run, when it was not the program's completion ("" then)."""
    ended_by, at = summary.get("ended_by"), summary["plc_time_s"]
    if ended_by == "timeout":
        limit = summary.get("time_limit") or {"by": "--timeout", "s": at}   # (then the drive is stopped)
        if limit["by"] == "--timeout":
            return f" — ended by --timeout after {limit['s']:g} s"
        return f" — ended by the time allowed, {limit['s']:g} s (estimated from the program; --timeout sets it)"
    if ended_by == "cpu_stop":
        return f" — ended by the CPU in STOP at {summary['cpu']['stopped_at_s']:.1f} s"
    if ended_by == "interrupted":
        stop = summary.get("interrupted") or {}
        return f" — interrupted ({stop.get('signal', 'SIGINT')}) at {stop.get('t_s', at):.1f} s"
    return ""


def format_summary(summary: dict) -> str:
    source = summary["rotation_source"]
    counted = "" if source["kind"] == "plant" else f" ({source['label']})"
    lines = [f"program: {summary['program']}",
             (f"completed: {'yes' if summary['completed'] else 'no'}{format_ending(summary)}; "
              f"rotations {summary['rotations']} of {summary['count_limit']}{counted}; "
              f"{summary['plc_time_s']:.1f} s PLC time, {summary['scans']} scans"),
             "", f"{'step':>4} {'pass':>4} {'wanted km/h':>12} {'reached km/h':>13} {'error':>8} {'rotations':>10}"]
    for s in summary["steps"]:
        lines.append(f"{s['step']:>4} {s['cycle']:>4} {s['speed_kmh_wanted']:>12.3f} {s['speed_kmh_reached']:>13.3f} "
                     f"{s['error_kmh']:>+8.3f} {s['rotations']:>10}")
    lines.append("")
    lines.append("stops: " + (", ".join(f"{x['reason']}{f' ({c})' if (c := x.get('cause')) else ''} "
                                        f"at {x['t_s']:.1f} s ({x['rotations']} rot)"
                                        for x in summary["stops"]) or "none"))
    cpu = summary["cpu"]
    if cpu["stopped_at_s"] is not None:
        lines.append(f"CPU in STOP at {cpu['stopped_at_s']:.1f} s: {cpu['stop_reason']}; outputs at their safe values "
                     "and no more requests to the drive: CHECK THAT THE DRUM HAS STOPPED")
    for r in summary["refused_starts"]:
        lines.append(f"start refused at {r['t_s']:.1f} s: {r['why']}")
    stop = summary.get("interrupted")
    if stop:
        lines.append(f"interrupted at {stop['t_s']:.1f} s ({stop['signal']}); the stop to the drive: {stop['drive_stop']}"
                     + ("" if stop["drive_stop"] == "acknowledged" else "; CHECK THAT THE DRUM HAS STOPPED"))
    if summary.get("plant"):
        temps = ", ".join("broken" if t is None else f"{t:.1f}" for t in summary["plant"]["thermocouples_c"])
        lines.append(f"plant: {summary['plant']['kind']}, thermocouples at the end [°C]: {temps}")
    if summary.get("trace"):
        lines.append(format_kept(summary["trace"]))
    m = summary["modbus"]
    lines.append(f"modbus: {m['transactions']} transactions, {m['retries']} retries, "
                 f"wire time {m['wire_time_s']:.1f} s; status {m['by_status']}")
    return "\n".join(lines)


def open_trace_writer(options: TraceOptions, quiet: bool = False) -> GuardedWriter | None:
    """The run's trace as the options ask for it, checked now and opened when the CPU starts, so a run
    refused before leaves the last trace alone; a disk that fails later ends the trace, not the run."""
    if options.off:
        if options.path or options.max_size or options.keep:
            raise ValueError("--no-trace writes no trace, so --trace, --trace-max and --trace-keep have nothing to do")
        return None
    path = Path(options.path or "camdrum-out/trace")
    max_bytes = options.max_size and parse_size(options.max_size)
    keep_ns = options.keep and parse_duration(options.keep)
    check_writer(path, max_bytes, keep_ns)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)          # a folder for it: nothing recorded is touched
    except (FileExistsError, NotADirectoryError):
        raise PLCError(f"--trace {path}: cannot write a trace there (a file is in the way of its folder)") from None
    except OSError as exc:
        raise PLCError(f"--trace {path}: cannot write a trace there ({exc.strerror or exc})") from None
    if not os.access(path.parent, os.W_OK | os.X_OK):
        raise PLCError(f"--trace {path}: cannot write a trace there ({path.parent} is not writable)")
    aside = previous_place(path)
    say = (lambda text: None) if quiet else (lambda text: print(f"camdrum run: {text}", file=sys.stderr, flush=True))

    def open_now():
        if keep_previous(path, aside):
            say(f"the previous run's trace is kept as {aside}")
        return open_writer(path, max_bytes=max_bytes, keep_ns=keep_ns)

    return GuardedWriter(path, open_now, lambda text: print(f"camdrum run: warning: {text}", file=sys.stderr,
                                                            flush=True))


def previous_place(path: Path) -> Path:
    """Where the trace a previous run left at `path` is kept: ``NAME.previous`` (``NAME.previous.jsonl``),
    in place of an older one; refused if something that is not a trace is there."""
    if path.suffix == ".jsonl":
        aside = path.with_name(f"{path.stem}.previous.jsonl")
        in_the_way = path.is_file() and aside.exists() and not aside.is_file()
    else:
        aside = path.with_name(f"{path.name}.previous")
        in_the_way = is_compact_trace(path) and aside.exists() and not is_compact_trace(aside)
    if in_the_way:
        raise PLCError(f"{aside}: in the way of keeping the previous run's trace, and not a trace; move it")
    return aside


def keep_previous(path: Path, aside: Path) -> bool:
    """Move the trace at `path` to `aside` (see `previous_place`); False if there was none. A restart
    after a stop in the night must not wipe the record of that stop."""
    if not (path.is_file() if path.suffix == ".jsonl" else is_compact_trace(path)):
        return False
    if aside.is_dir():
        shutil.rmtree(aside)
    os.replace(path, aside)
    return True


class Interrupt:
    """Ctrl-C (SIGINT) and SIGTERM while a run is on: the first ends the run between two scans, so it
    can stop the drive and print its summary; a second gives up at once (KeyboardInterrupt)."""

    def __init__(self) -> None:
        self.signal: str | None = None
        self._previous: dict = {}

    def is_set(self) -> bool:
        return self.signal is not None

    def _on_signal(self, signum: int, frame: Any) -> None:
        if self.signal is not None:
            raise KeyboardInterrupt
        self.signal = signal.Signals(signum).name

    def __enter__(self) -> Self:
        if threading.current_thread() is threading.main_thread():   # only there can Python catch signals
            self._previous = {sig: signal.signal(sig, self._on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)


def main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    try:
        program = load_program(args.program)
        tags = TagTable.load(tags_path())
        actions = [parse_at(a, tags) for a in args.at]
        if args.actions:
            actions += load_actions(args.actions, tags)
        trace = open_trace_writer(TraceOptions.from_args(args), args.quiet)
        plant = make_plant(args.plant, fmu_map=args.fmu_map) if args.plant.startswith("fmu:") else args.plant
        if args.fmu_map and not args.plant.startswith("fmu:"):
            raise ValueError("--fmu-map goes with --plant fmu:MODEL.fmu")
        session = build_session(program, plant=plant, wiring=wiring_of(args),
                                drive=DriveOptions(profile=args.profile, device=args.port, emulated=args.emulated_drive),
                                timing=Timing(args.cycle_ms, args.plant_step_ms), rotations=args.rotations,
                                actions=actions or None, trace=trace, tags=tags, verbose=not args.quiet)
    except (ProgramFileError, DriveConfigError, ActionError, PLCError, ValueError) as exc:
        print(f"camdrum run: {exc}", file=sys.stderr)
        return 2
    try:
        servers = comm_cli.start(args, session.cpu, prog="camdrum run")
    except (PLCError, ValueError) as exc:
        session.close()
        print(f"camdrum run: {exc}", file=sys.stderr)
        return 2
    if servers is not None:
        session.close_last(servers.stop)
    timeout = args.timeout or estimate_duration_s(program, session.drive.accel_s if session.drive else 5.0)
    session.progress(f"{program.name}: {program.count_limit} rotations, {WIRING_TEXT[session.wiring]}")
    session.progress(f"rotations: {session.rotations_label}")
    if session.rotations is not None and session.rotations.kind == "none":
        print("camdrum run: warning: no rotation source, so the count stays at 0 and the program cannot "
              f"complete; give --rotations ({SPEC_HELP})", file=sys.stderr)
    wall0 = time.perf_counter()
    stop, cut_short = None, False
    try:
        with Interrupt() as interrupt:
            session.run_program(timeout, interrupt.is_set)
            if interrupt.is_set():
                stop = {"signal": interrupt.signal, "t_s": round(session.elapsed_s, 3)}
                session.progress(f"interrupted ({interrupt.signal}): stopping the drive")
                stop["drive_stop"] = session.stop_drive()
                session.progress(f"the stop to the drive: {stop['drive_stop']}")
    except KeyboardInterrupt:
        stop = {**(stop or {"signal": "SIGINT", "t_s": round(session.elapsed_s, 3)}),
                "drive_stop": "not waited for (interrupted twice)"}
        session.progress("interrupted again: leaving without waiting for the drive")
        cut_short = True                # mid-scan, maybe mid-record: the trace is left as a crash leaves it
        session.ended_by = "interrupted"
    finally:
        session.close()
    summary = session.summary()
    summary["time_limit"] = {"s": round(timeout, 3), "by": "--timeout" if args.timeout else "estimate"}
    summary["wall_time_s"] = round(time.perf_counter() - wall0, 3)
    if stop is not None:
        summary["interrupted"] = stop
    if trace is not None:
        if not cut_short:
            session.cpu.close()
        summary["trace"] = trace.kept()
    print(format_summary(summary))
    if args.json:
        out = Path(args.json)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(summary, indent=2))
    if stop is not None:
        return 128 + signal.Signals[stop["signal"]].value
    return 0 if summary["completed"] else 1
