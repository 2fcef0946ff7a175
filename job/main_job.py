"""`camdrum run`: the soft-PLC running the Cam Drum program against a drive and a plant.

Three ways to run:
- embedded (default): the emulated drive and the plant in-process, Modbus RTU
  frames over the in-process link, all in virtual time (deterministic, many
  times faster than real time);
- ``--realtime``: the same, but the frames go over a linked pty pair to the drive
  emulator's RTU server in a thread, in real time;
- ``--port DEV --profile NAME``: a real drive on a serial port, in real time, with
  the drum's revolutions from ``--rotations`` (a Modbus I/O module, or an
  estimate from the drive's output frequency).

A test program runs with scripted HMI actions (by default: initialise, select
program control, start), progress goes to stderr and a summary to stdout
(``--json FILE`` for a machine-readable copy). The trace is a compact trace directory
(``--trace NAME.jsonl`` for JSON Lines), bounded by ``--trace-max`` / ``--trace-keep``.

For an HMI: `build_session(...)` gives a `Session` whose `.cpu` has `read()` and
`queue_write()`, with `.step()`, `.run_for(s)` and `.run_forever(stop_event)`.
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
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from drive_sim.coupling import DrivePlant
from drive_sim.drive import Drive
from drive_sim.faults import FaultConfig, Faults
from rig.constants import KMH_PER_DRUM_HZ
from rig.profile import load_profile
from rig.yamlconfig import ConfigError as DriveConfigError
from drive_sim.slave import RtuSlave
from drive_sim.standin import StandinPlant
from plc.clock import RealClock, VirtualClock
from plc.comm import cli as comm_cli
from plc.config import CPUConfig
from plc.cpu import CPU
from plc.errors import PLCError, ProgramError
from plc.modbus import Port
from plc.modbus_link import InProcessLink, LineSettings, SerialLink
from plc.tags import TagTable
from plc.trace import GuardedWriter, check_writer, format_kept, open_writer, parse_duration, parse_size
from plc.trace_segments import is_compact_trace

from networks.actions import Action, ActionError, ActionRunner, load_actions, parse_at
from networks.drive_map import STOP, DriveMap
from networks.n03_05_send_logic import STATUS_DRIVE_FAULTED, WRITING
from networks.n17_stop_request import REASONS
from job.plant_io import FieldIO, PlantIO
from networks.program import build_program, tags_path
from networks.program_file import ProgramFileError, TestProgram, load_program
from job.rotation_source import PLANT_LABEL, SPEC_HELP, NoRotations, make_source
from job.serial_line import SerialLine

DEFAULT_ACTIONS = ("t=0.1s:press Init_Button", "t=0.4s:press Program_Button", "t=0.7s:press Start_Button")
PLANTS = ("standin", "suspension")
STOP_WAIT_S = 5.0
"""How long an interrupted run scans on for the drive to take its stop: a transaction in flight,
then the stop write with Modbus_Master's RESP_TO of 1 s and 2 retries."""
REFUSALS = range(0x8381, 0x8385)
"""Modbus_Master STATUS for an exception reply (01, 02, 03, 04 and above): asking again will not help."""


def make_plant(name: str):
    """The plant behind the drive: the stand-in, or the suspension-on-drum model."""
    if name == "standin":
        return StandinPlant()
    if name == "suspension":
        try:
            from drive_sim.plant.drum_plant import DrumPlant
        except ImportError as exc:
            raise ValueError(f"--plant suspension: the suspension plant is not available ({exc})") from None
        return DrumPlant()
    raise ValueError(f"--plant {name!r}: expected one of {', '.join(PLANTS)}")


@dataclass
class StepRecord:
    step: int
    cycle: int
    speed_kmh_wanted: float
    """The program's speed for the step (one of the seven presets)."""
    speed_kmh_programmed: float
    """What the PLC computes from the preset frequency stored in the drive (network 23)."""
    start_count: int
    start_s: float
    rotations: int = 0
    speed_kmh_reached: float = 0.0
    end_s: float = 0.0


@dataclass
class Observer:
    """Watches the PLC after each scan: steps, stops, completion."""

    steps: list[StepRecord] = field(default_factory=list)
    stops: list[dict] = field(default_factory=list)
    refusals: list[dict] = field(default_factory=list)
    """Starts that did not happen: a stop trigger stood, or the drive refused the write."""
    _step_key: tuple = (0, 0)
    _stop_count: int = 0
    _refused: bool = False

    def after_scan(self, session: "Session") -> None:
        cpu = session.cpu
        key = (cpu.read("Step_Number"), cpu.read("Cycle_Number"))
        active = cpu.read("Program_Active")
        count = cpu.read("HSC1_Count")
        now_s = session.elapsed_s
        if key != self._step_key and key[0] > 0 and active:
            if self.steps:
                self._update(session, count, now_s, True)
            wanted = session.program.steps[key[0] - 1].speed_kmh
            self.steps.append(StepRecord(key[0], key[1], wanted, round(cpu.read("Speed_Wanted_kmh"), 4),
                                         count, now_s))
            self._step_key = key
            session.progress(f"step {key[0]} (pass {key[1]}): {wanted:g} km/h "
                             f"(preset {cpu.read('Active_Preset')}: {self.steps[-1].speed_kmh_programmed:.3f} km/h)")
        elif self.steps:
            self._update(session, count, now_s, active)
        n = cpu.read("Stop_Count")
        if n != self._stop_count:
            self._stop_count = n
            reason = REASONS.get(cpu.read("Stop_Reason"), "unknown")
            self.stops.append({"reason": reason, "t_s": round(now_s, 3),
                               "rotations": cpu.read("Rotations_Since_Reset")})
            session.progress(f"stop: {reason} at {now_s:.1f} s")
        refused = cpu.read("Start_Refused")
        if refused and not self._refused:
            if cpu.read("Drive_Fault"):
                why = f"the drive is faulted (exception 04, STATUS 16#{STATUS_DRIVE_FAULTED:04X})"
            elif cpu.read("Comm_Fault"):
                why = "no communication with the drive (comm fault)"
            elif cpu.read("Stop_Temperature"):
                why = "a thermometer is outside its interval"
            elif cpu.read("Stop_TC_Fault"):
                why = "an active thermocouple is faulty"
            else:
                why = f"the drive refused the write (STATUS 16#{cpu.read('MB_STATUS'):04X})"
            self.refusals.append({"t_s": round(now_s, 3), "why": why})
            session.progress(f"start refused at {now_s:.1f} s: {why}")
        self._refused = refused

    def _update(self, session: "Session", count: int, now_s: float, active: bool) -> None:
        """Follow the step while it runs; once stopped, keep what it had reached (not the coast-down)."""
        last = self.steps[-1]
        if active or not last.end_s:
            last.rotations = count - last.start_count
            if session.drive_plant is not None:
                reached = session.io.state.drum_hz * KMH_PER_DRUM_HZ
            else:  # a real drive: what the PLC computes from the drive's actual frequency
                reached = session.cpu.read("Speed_Actual_kmh")
            last.speed_kmh_reached = round(reached, 4)
            last.end_s = now_s


@dataclass
class Session:
    """A running soft-PLC with its drive and plant (or a real drive)."""

    cpu: CPU
    program: TestProgram
    port: Port
    io: Any
    drive: Drive | None = None
    slave: RtuSlave | None = None
    line: SerialLine | None = None
    """The cable to the emulated drive (scripted cuts and silences); None with a real drive."""
    rotations: Any = None
    """The rotation source feeding HSC1 (`job.rotation_source`); None: the plant's drum."""
    plant: Any = None
    drive_plant: DrivePlant | None = None
    runner: ActionRunner | None = None
    observer: Observer = field(default_factory=Observer)
    verbose: bool = True
    realtime: bool = False
    t0_ns: int = 0
    """The CPU clock at start-up (at build time until then): scripted times and PLC times count from it."""
    _closers: list = field(default_factory=list)
    _last_progress: float = 0.0
    cpu_stop_s: float | None = None     # PLC time at which the CPU went to STOP by itself

    @property
    def elapsed_s(self) -> float:
        return (self.cpu.now_ns - self.t0_ns) / 1e9

    @property
    def master(self):
        return self.cpu.program.networks[1].master

    def progress(self, text: str) -> None:
        if self.verbose:
            print(f"[{self.elapsed_s:9.2f} s] {text}", file=sys.stderr, flush=True)

    def start(self) -> None:
        """STARTUP, once: the CPU goes to RUN."""
        if self.cpu.mode == "STOP" and self.cpu.scan_count == 0 and self.cpu.stop_reason is None:
            self.t0_ns = self.cpu.now_ns
            self.cpu.startup()

    def step(self) -> None:
        """One PLC scan (with the scripted actions due before it)."""
        self.start()
        if self.runner is not None:
            self.runner.before_scan(self.cpu.now_ns - self.t0_ns, self.io.hsc.count)
        self.cpu.scan()
        self.observer.after_scan(self)

    def run_for(self, seconds: float) -> None:
        self.start()
        end = self.cpu.now_ns + round(seconds * 1e9)
        while self.cpu.now_ns < end and self.cpu.mode == "RUN":
            self.step()

    def run_forever(self, stop_event: threading.Event) -> None:
        """Scan until `stop_event` is set (real time: the clock paces the cycles)."""
        self.start()
        while not stop_event.is_set() and self.cpu.mode == "RUN":
            self.step()

    @property
    def completed(self) -> bool:
        return bool(self.cpu.read("Program_Completed"))

    @property
    def rotations_label(self) -> str:
        return PLANT_LABEL if self.rotations is None else self.rotations.label

    def _stopped(self) -> bool:
        """The drum has stopped: the plant says so, or (a real drive) the output frequency read back is 0."""
        if self.drive_plant is not None:
            return abs(self.io.state.drum_hz) < 1e-6
        return self.cpu.read("Drive_Output_Hz") == 0

    def run_program(self, timeout_s: float, interrupted: Callable[[], bool] | None = None) -> bool:
        """Run until the program completes and the drum has stopped, `timeout_s` of PLC time has
        passed, or `interrupted()` says so (asked between scans, so no scan is cut short)."""
        self.start()
        end = self.cpu.now_ns + round(timeout_s * 1e9)
        report_every = 10.0
        counted = "~" if self.rotations is not None and self.rotations.estimate else ""
        while self.cpu.now_ns < end and self.cpu.mode == "RUN" and not (interrupted and interrupted()):
            try:
                self.step()
            except ProgramError:        # the CPU is in STOP now; the summary says why
                break
            if self.completed and self._stopped() and not self.cpu.read("Program_Active"):
                break
            now_s = self.elapsed_s
            if now_s - self._last_progress >= report_every:
                self._last_progress = now_s
                note = {"none": " (nothing counts rotations)", "estimate": " (estimate)"}.get(
                    getattr(self.rotations, "kind", None), "")
                problem = (self.rotations.status().get("last_error") if self.rotations is not None else None)
                self.progress(f"rotations {counted}{self.cpu.read('Rotations_Since_Reset')}/"
                              f"{self.cpu.read('Count_Limit')}{note}, {self.cpu.read('Speed_Actual_kmh'):.2f} km/h, "
                              f"{self.cpu.read('Time_Remaining_s'):.0f} s to go"
                              + (f"; rotation source: {problem}" if problem else ""))
        if self.cpu.mode == "STOP":
            self.cpu_stop_s = round(self.elapsed_s, 3)
            self.progress(f"CPU in STOP: {self.cpu.stop_reason}")
        return self.completed

    def stop_drive(self, wait_s: float = STOP_WAIT_S) -> str:
        """Press the stop button, as the technician would, and scan on until the drive has taken the
        stop write; what became of it: "acknowledged", "refused (...)" or "no answer ...".

        For a run cut short: the program's own stop goes out in the program's order, and the trace
        records it like any other stop. Scripted actions no longer fire.
        """
        cpu = self.cpu
        if cpu.mode != "RUN":
            return f"not sent: the PLC is in {cpu.mode}"
        end = cpu.now_ns + round(wait_s * 1e9)
        cpu.queue_write("Stop_Button", True)
        pressed, stopping = True, False
        while cpu.now_ns < end and cpu.mode == "RUN":
            cpu.scan()
            self.observer.after_scan(self)
            if pressed:                                  # the rising edge is in; release the button
                cpu.queue_write("Stop_Button", False)
                pressed = False
            was_stopping = stopping
            stopping = cpu.read("Bus_Owner") == WRITING and cpu.read("Write_Kind") == STOP
            if was_stopping and not stopping:            # the stop's transaction ended in this scan
                if cpu.read("MB_DONE"):
                    return "acknowledged"
                status = cpu.read("MB_STATUS")
                if status in REFUSALS:
                    return f"refused (STATUS 16#{status:04X})"
        return f"no answer within {wait_s:g} s" if cpu.mode == "RUN" else f"not sent: the PLC went to {cpu.mode}"

    def summary(self) -> dict:
        cpu = self.cpu
        link_stats = self.port.link.stats.as_dict()
        return {
            "program": self.program.name,
            "completed": self.completed,
            "rotations": int(cpu.read("Rotations_Since_Reset")),
            "count_limit": int(cpu.read("Count_Limit")),
            "plc_time_s": round(self.elapsed_s, 3),
            "scans": cpu.scan_count,
            "steps": [
                {"step": s.step, "cycle": s.cycle, "speed_kmh_wanted": s.speed_kmh_wanted,
                 "speed_kmh_programmed": s.speed_kmh_programmed, "speed_kmh_reached": s.speed_kmh_reached, "rotations": s.rotations,
                 "error_kmh": round(s.speed_kmh_reached - s.speed_kmh_wanted, 4)}
                for s in self.observer.steps
            ],
            "cpu": {"mode": cpu.mode, "stop_reason": cpu.stop_reason, "stopped_at_s": self.cpu_stop_s},
            "rotation_source": self._rotation_summary(),
            "stops": self.observer.stops,
            "refused_starts": self.observer.refusals,
            "actions": self.runner.log if self.runner is not None else [],
            "plant": self._plant_summary(),
            "modbus": {
                **link_stats,
                "requests": self.master.requests,
                "master_by_status": {f"16#{k:04X}": v for k, v in sorted(self.master.by_status.items())},
            },
        }

    def _rotation_summary(self) -> dict:
        src = self.rotations
        if src is None:
            return {"kind": "plant", "estimate": False, "label": PLANT_LABEL}
        return {"kind": src.kind, "estimate": src.estimate, "label": src.label, **src.status()}

    def _plant_summary(self) -> dict | None:
        if self.drive_plant is None:
            return None
        state = self.io.state
        return {"kind": type(self.plant).__name__, "drum_revolutions": round(state.drum_revolutions, 2),
                "thermocouples_c": [None if t is None else round(t, 2) for t in state.thermocouples_c]}

    def close(self) -> None:
        for close in reversed(self._closers):
            close()
        self._closers.clear()


def build_session(program: str | TestProgram = "demo", *, profile: str = "nfo-sinus", plant: str = "standin",
                  cycle_ms: float = 10.0, realtime: bool = False, port: str | None = None,
                  trace: str | Path | None = None, actions: list[Action] | None = None,
                  faults: FaultConfig | None = None, plant_step_ms: float | None = None,
                  watchdog_ms: int = 1000, verbose: bool = False, tags: TagTable | None = None,
                  paced: bool = False, rotations: str | None = None, emulated_drive: bool = False) -> Session:
    """Build the PLC, its program and what it drives; nothing runs until `step()`.

    `port` (a real drive on a serial device) implies real time and no emulated drive.
    `paced` keeps the in-process link but runs on the real clock (an HMI on the
    embedded bench); `realtime` goes over a pty pair to the drive's RTU server.
    `rotations` names HSC1's source (`job.rotation_source`): by default the
    plant's drum with the emulated drive, and none with a real one. On `port` the
    profile's emulator_only fields are refused, unless `emulated_drive` says the far end is `camdrum drive`.
    """
    test_program = program if isinstance(program, TestProgram) else load_program(program)
    prof = load_profile(profile)
    dmap = DriveMap.from_profile(prof, real_drive=port is not None and not emulated_drive)  # before the port opens
    tags = tags or TagTable.load(tags_path())
    cycle_ns = round(cycle_ms * 1e6)
    realtime = realtime or port is not None
    closers: list = []
    drive = slave = plant_obj = drive_plant = None
    t0 = time.monotonic_ns() if realtime or paced else 0
    if port is None:
        drive = Drive(prof, watchdog_ms=watchdog_ms, t0_ns=t0)
        slave = RtuSlave(drive, 1, Faults(faults))
        plant_obj = make_plant(plant)
        if (realtime or paced) and hasattr(plant_obj, "prepare"):
            plant_obj.prepare(max(s.speed_kmh for s in test_program.steps) * 1.1)
        if plant_step_ms is None:
            # The stand-in is exact over any step with a linear ramp: one step per cycle.
            # The suspension plant resolves its own dynamics inside each call (tabulated per
            # revolution, or the kernel at its own step), so 10 ms keeps long runs cheap.
            plant_step_ms = cycle_ms if plant == "standin" else 10.0
        step_ns = round(plant_step_ms * 1e6)
        drive_plant = DrivePlant(drive, plant_obj, step_ns=step_ns)
    lock = threading.Lock()
    line = SerialLine(slave, lock if realtime else None) if slave is not None else None
    if not realtime:
        link = InProcessLink(line.handle_frame, LineSettings())
    elif port is not None:
        link = SerialLink(port, LineSettings())
        closers.append(link.close)
    else:
        from drive_sim.pty import open_pty_pair
        from drive_sim.server import RtuServer

        pair = open_pty_pair()
        stop = threading.Event()
        server = RtuServer(pair.fd, line)
        thread = threading.Thread(target=server.serve, args=(stop,), name="drive-rtu", daemon=True)
        thread.start()
        link = SerialLink(pair.path, LineSettings())
        closers += [pair.close, lambda: thread.join(timeout=2), stop.set, link.close]
    mb_port = Port(link)
    prog = build_program(dmap, mb_port, test_program)
    try:  # a rotation source or an action (an ActionError is a ValueError) refused: close what is open
        source = make_source(rotations, emulated=drive_plant is not None,
                             read_hz=lambda: cpu.read("Drive_Output_Hz"))
        if source is not None:
            closers.append(source.close)
        if drive_plant is not None:
            io = PlantIO(drive_plant, lock=lock if realtime else None, rotations=source)
        else:
            io = FieldIO(source or NoRotations())
        if realtime or paced:
            clock, config = RealClock(), CPUConfig(min_cycle_ms=max(1, round(cycle_ms)))
        else:
            clock, config = VirtualClock(cycle_ns), CPUConfig()
        cpu = CPU(prog, tags, io, clock, config, trace=trace)
        acts = list(actions) if actions is not None else [parse_at(a) for a in DEFAULT_ACTIONS]
        runner = ActionRunner(cpu, acts, thermocouples=io.thermocouples, line=line)
    except ValueError:
        for close in reversed(closers):
            close()
        raise
    session = Session(cpu=cpu, program=test_program, port=mb_port, io=io, drive=drive, slave=slave, line=line,
                      rotations=source, plant=plant_obj, drive_plant=drive_plant, runner=runner, verbose=verbose,
                      realtime=realtime, t0_ns=t0, _closers=closers)
    runner.on_fire = lambda what: session.progress(f"action: {what}")
    return session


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
    p.add_argument("--plant", default="suspension", choices=PLANTS,
                   help="what turns behind the emulated drive: the suspension-on-drum model (default) or the stand-in")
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


def estimate_duration_s(program: TestProgram, accel_s_per_50hz: float) -> float:
    """PLC time the program needs at its speeds, plus ramps and margin [s]."""
    run = sum(s.rotations / (s.speed_kmh / KMH_PER_DRUM_HZ) for s in program.steps) * program.cycles
    limit_scale = program.count_limit / max(program.total_rotations, 1)
    return run * max(limit_scale, 1.0) + 2 * accel_s_per_50hz * (program.cycles * len(program.steps) + 2) + 10


def format_summary(summary: dict) -> str:
    source = summary["rotation_source"]
    counted = "" if source["kind"] == "plant" else f" ({source['label']})"
    lines = [f"program: {summary['program']}",
             f"completed: {'yes' if summary['completed'] else 'no'}; rotations {summary['rotations']} "
             f"of {summary['count_limit']}{counted}; {summary['plc_time_s']:.1f} s PLC time, {summary['scans']} scans",
             "", f"{'step':>4} {'pass':>4} {'wanted km/h':>12} {'reached km/h':>13} {'error':>8} {'rotations':>10}"]
    for s in summary["steps"]:
        lines.append(f"{s['step']:>4} {s['cycle']:>4} {s['speed_kmh_wanted']:>12.3f} {s['speed_kmh_reached']:>13.3f} "
                     f"{s['error_kmh']:>+8.3f} {s['rotations']:>10}")
    lines.append("")
    lines.append("stops: " + (", ".join(f"{x['reason']} at {x['t_s']:.1f} s ({x['rotations']} rot)"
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


def open_trace_writer(args: argparse.Namespace) -> GuardedWriter | None:
    """The run's trace as the options ask for it, checked now and opened when the CPU starts, so a run
    refused before leaves the last trace alone; a disk that fails later ends the trace, not the run."""
    if args.no_trace:
        if args.trace or args.trace_max or args.trace_keep:
            raise ValueError("--no-trace writes no trace, so --trace, --trace-max and --trace-keep have nothing to do")
        return None
    path = Path(args.trace or "camdrum-out/trace")
    max_bytes = args.trace_max and parse_size(args.trace_max)
    keep_ns = args.trace_keep and parse_duration(args.trace_keep)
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
    say = (lambda text: None) if args.quiet else (lambda text: print(f"camdrum run: {text}", file=sys.stderr, flush=True))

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

    def __enter__(self) -> "Interrupt":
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
        trace = open_trace_writer(args)
        session = build_session(program, profile=args.profile, plant=args.plant, cycle_ms=args.cycle_ms,
                                plant_step_ms=args.plant_step_ms, realtime=args.realtime, port=args.port, trace=trace,
                                actions=actions or None, verbose=not args.quiet, tags=tags, rotations=args.rotations,
                                paced=comm_cli.requested(args),   # clients watch it live: real time
                                emulated_drive=args.emulated_drive)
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
        session._closers.insert(0, servers.stop)
    timeout = args.timeout or estimate_duration_s(program, session.drive.accel_s if session.drive else 5.0)
    mode = "real drive" if args.port else ("real time over a pty pair" if session.realtime else
                                            "real time, for the communication doors" if servers else "virtual time")
    session.progress(f"{program.name}: {program.count_limit} rotations, {mode}")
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
    finally:
        session.close()
    summary = session.summary()
    summary["wall_time_s"] = round(time.perf_counter() - wall0, 3)
    if stop is not None:
        summary["interrupted"] = stop
    if trace is not None:
        if not cut_short:
            session.cpu.close()
        summary["trace"] = trace.kept()
    print(format_summary(summary))
    if args.json:
        Path(args.json).write_text(json.dumps(summary, indent=2))
    if stop is not None:
        return 128 + signal.Signals[stop["signal"]].value
    return 0 if summary["completed"] else 1
