"""The main job as a library: the soft-PLC running the Cam Drum program against a drive and a plant.

`build_session(program, plant=, wiring=, ...)` wires the test program's PLC program to a
drive and a plant and returns a `Session`; nothing runs until `step()`. Its `.cpu` has
`read()` and `queue_write()` for an HMI; `.step()`, `.run_for(s)`, `.run_forever(stop_event)`
and `.run_program(timeout_s)` scan it, and `.summary()` says what happened. The command line
(`camdrum run`) is `job.run_cli`.
"""
from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

from drive_sim.coupling import DrivePlant
from drive_sim.drive import Drive
from drive_sim.faults import FaultConfig, Faults
from drive_sim.plant_api import Plant
from drive_sim.slave import RtuSlave
from drive_sim.standin import StandinPlant
from job.plant_io import FieldIO, PlantIO
from job.rotation_source import PLANT_LABEL, NoRotations, make_source
from job.serial_line import SerialLine
from networks.actions import Action, ActionRunner, parse_at
from networks.drive_map import STOP, DriveMap
from networks.n03_05_send_logic import STATUS_DRIVE_FAULTED, WRITING
from networks.n17_stop_request import REASONS
from networks.n30_drive_supervision import CAUSES
from networks.program import build_program, tags_path
from networks.program_file import TestProgram, load_program
from plc.clock import RealClock, VirtualClock
from plc.config import CPUConfig
from plc.cpu import CPU
from plc.errors import ProgramError
from plc.modbus import Modbus_Master, Port
from plc.modbus_link import SLAVE_REFUSALS, InProcessLink, SerialLink
from plc.rtu_line import LineFormat
from plc.program import Program
from plc.tags import TagTable
from rig.constants import KMH_PER_DRUM_HZ
from rig.profile import load_profile

DEFAULT_ACTIONS = ("t=0.1s:press Init_Button", "t=0.4s:press Program_Button", "t=0.7s:press Start_Button")
PLANTS = ("standin", "suspension")
STOP_WAIT_S = 5.0
"""How long an interrupted run scans on for the drive to take its stop: a transaction in flight,
then the stop write with Modbus_Master's RESP_TO of 1 s and 2 retries."""
ENDINGS = ("completed", "timeout", "cpu_stop", "interrupted")
"""What ended `Session.run_program` (the summary's `ended_by`)."""

ProgramFactory = Callable[[DriveMap, Port, TestProgram], Program]
"""Builds the PLC program the CPU runs from the drive's register map, the Modbus port and the test program."""


class Wiring(Enum):
    """How the PLC reaches its drive, and on which clock it runs."""

    EMBEDDED = "embedded"
    """The emulated drive and the plant in-process, frames over the in-process link, in virtual time
    (deterministic, many times faster than real time)."""
    PACED = "paced"
    """The same in-process wiring on the real clock, for what watches it live (an HMI, the communication doors)."""
    PTY = "pty"
    """Real time, the frames over a linked pty pair to the drive emulator's RTU server in a thread."""
    PORT = "port"
    """A real drive on a serial device (`DriveOptions.device`), in real time; no emulated drive or plant."""

    @property
    def real_time(self) -> bool:
        return self is not Wiring.EMBEDDED

    @property
    def threaded(self) -> bool:
        """The drive answers from another thread (the pty's RTU server), so the plant needs a lock."""
        return self is Wiring.PTY


@dataclass(frozen=True)
class DriveOptions:
    """The drive: its register profile; the serial device of a real one; the emulated one's watchdog and faults."""

    profile: str = "nfo-sinus"
    device: str | None = None
    """The serial device of a real drive: given with `Wiring.PORT`, and only then."""
    emulated: bool = False
    """The drive on `device` is the emulator (`camdrum drive`): its profile's emulator_only fields are allowed."""
    watchdog_ms: int = 1000
    faults: FaultConfig | None = None


@dataclass(frozen=True)
class Timing:
    """The PLC's cycle and the drive/plant coupling step."""

    cycle_ms: float = 10.0
    """The cycle in virtual time, or the minimum cycle in real time [ms]."""
    plant_step_ms: float | None = None
    """The coupling step [ms]; None: one cycle for the stand-in, 10 ms for the suspension plant."""


def make_plant(name: str, top_kmh: float | None = None, verbose: bool = False, fmu_map: str | None = None) -> Plant:
    """The plant behind the drive: the stand-in, or the suspension-on-drum model with its speed
    tables built up to `top_kmh` (for real time, where a table built on first use would stall the
    scan that needs it), or with only its kernels compiled; or `fmu:MODEL.fmu`, the drum with an
    FMU's suspension (`drive_sim.plant.fmu_plant`, mapped by the YAML file `fmu_map`, or as
    `camdrum fmu export` makes them when None).

    The suspension model's import and its tables take a while (numba compiles its kernels on the
    first run after an install, then loads them from its cache); verbose, it says so on stderr.
    """
    if name == "standin":
        return StandinPlant()
    if name.startswith("fmu:"):
        try:
            import fmpy  # noqa: F401  (the FMU plant's runner: an optional extra)
        except ImportError:
            raise ValueError(f"--plant {name}: FMPy is not installed (pip install '.[fmu]')") from None
        from drive_sim.plant.fmu_plant import EXPORTED_MAP, FmuPlant

        return FmuPlant(name.removeprefix("fmu:"), fmu_map or EXPORTED_MAP)
    if fmu_map is not None:
        raise ValueError("--fmu-map goes with --plant fmu:MODEL.fmu")
    if name != "suspension":
        raise ValueError(f"--plant {name!r}: expected one of {', '.join(PLANTS)}, or fmu:MODEL.fmu")
    _say(verbose, "building the suspension plant's tables (the first run after an install compiles "
                  "its numba kernels: about 20 s; later runs load them from the cache)")
    started = time.perf_counter()
    try:
        from drive_sim.plant.drum_plant import DrumPlant
    except ImportError as exc:
        raise ValueError(f"--plant suspension: the suspension plant is not available ({exc})") from None
    plant = DrumPlant()
    if top_kmh is None:
        plant.compile()
    else:
        plant.prepare(top_kmh)
    _say(verbose, f"the suspension plant is ready ({time.perf_counter() - started:.1f} s)")
    return plant


def _say(verbose: bool, text: str) -> None:
    """Progress before the CPU's clock starts (as `Session.progress` puts it, at PLC time 0)."""
    if verbose:
        print(f"[{0.0:9.2f} s] {text}", file=sys.stderr, flush=True)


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

    def after_scan(self, session: Session) -> None:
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
            stop = {"reason": reason, "t_s": round(now_s, 3), "rotations": cpu.read("Rotations_Since_Reset")}
            cause = CAUSES.get(cpu.read("Drive_Stop_Cause")) if cpu.read("Stop_Drive") else None
            if cause is not None:
                stop["cause"] = cause
            self.stops.append(stop)
            session.progress(f"stop: {reason}{f' ({cause})' if cause else ''} at {now_s:.1f} s")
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

    def _update(self, session: Session, count: int, now_s: float, active: bool) -> None:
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
    master: Modbus_Master
    """The program's Modbus_Master on `port`: the summary counts its requests and their endings."""
    drive: Drive | None = None
    slave: RtuSlave | None = None
    line: SerialLine | None = None
    """The cable to the emulated drive (scripted cuts and silences); None with a real drive."""
    rotations: Any = None
    """The rotation source feeding HSC1 (`job.rotation_source`); None: the plant's drum."""
    plant: Plant | None = None
    drive_plant: DrivePlant | None = None
    runner: ActionRunner | None = None
    observer: Observer = field(default_factory=Observer)
    verbose: bool = True
    wiring: Wiring = Wiring.EMBEDDED
    t0_ns: int | None = None
    """The CPU clock at start-up (None before it): scripted times and PLC times count from it."""
    _closers: list = field(default_factory=list)
    _last_progress: float = 0.0
    cpu_stop_s: float | None = None     # PLC time at which the CPU went to STOP by itself
    ended_by: str | None = None
    """What ended `run_program` (one of `ENDINGS`); None before it has run."""

    @property
    def elapsed_s(self) -> float:
        """PLC time since start-up [s]; 0 before it."""
        return 0.0 if self.t0_ns is None else (self.cpu.now_ns - self.t0_ns) / 1e9

    def progress(self, text: str) -> None:
        if self.verbose:
            print(f"[{self.elapsed_s:9.2f} s] {text}", file=sys.stderr, flush=True)

    def start(self) -> None:
        """STARTUP, once: the CPU goes to RUN, and its time begins.

        Called when the program is ready to scan: the plant's tables, the communication doors and
        the link are up. The CPU's time starts after its own preparation (`CPU.startup`), and the
        emulated drive and the plant, at rest since they were built, are brought to that time in one
        step, so the first cycle steps them only through its own time: no start-up work is charged
        to a cycle (in real time an OPC UA door can take seconds to come up).
        """
        if self.cpu.mode == "STOP" and self.cpu.scan_count == 0 and self.cpu.stop_reason is None:
            self.cpu.startup()
            self.t0_ns = self.cpu.started_ns
            if self.drive_plant is not None:
                self.io.rest_to(self.t0_ns)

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
        passed, the CPU goes to STOP, or `interrupted()` says so (asked between scans, so no scan is
        cut short); `ended_by` says which."""
        self.start()
        end = self.cpu.now_ns + round(timeout_s * 1e9)
        report_every = 10.0
        counted = "~" if self.rotations is not None and self.rotations.estimate else ""
        self.ended_by = "timeout"
        while self.cpu.now_ns < end and self.cpu.mode == "RUN":
            if interrupted and interrupted():
                self.ended_by = "interrupted"
                break
            try:
                self.step()
            except ProgramError:        # the CPU is in STOP now; the summary says why
                break
            if self.completed and self._stopped() and not self.cpu.read("Program_Active"):
                self.ended_by = "completed"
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
            self.ended_by = "cpu_stop"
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
                if status in SLAVE_REFUSALS:   # an exception reply: asking again will not help
                    return f"refused (STATUS 16#{status:04X})"
        return f"no answer within {wait_s:g} s" if cpu.mode == "RUN" else f"not sent: the PLC went to {cpu.mode}"

    def summary(self) -> dict:
        cpu = self.cpu
        link_stats = self.port.link.stats.as_dict()
        return {
            "program": self.program.name,
            "completed": self.completed,
            "ended_by": self.ended_by,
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

    def close_last(self, close: Callable[[], None]) -> None:
        """Have `close()` called when the session closes, after its own closers (e.g. servers on its CPU)."""
        self._closers.insert(0, close)

    def close(self) -> None:
        for close in reversed(self._closers):
            close()
        self._closers.clear()


def build_session(program: str | TestProgram = "demo", *, plc_program: ProgramFactory = build_program,
                  plant: str | Plant = "suspension", wiring: Wiring = Wiring.EMBEDDED,
                  drive: DriveOptions = DriveOptions(), timing: Timing = Timing(), rotations: str | None = None,
                  actions: list[Action] | None = None, trace: Any = None, tags: TagTable | None = None,
                  verbose: bool = False) -> Session:
    """Build the PLC, its program and what it drives; nothing runs until `step()`.

    program: the test program (a shipped name, a YAML file or a `TestProgram`);
    plc_program: what the CPU runs, built from it (default: the Cam Drum networks);
    plant: what turns behind the emulated drive (a name of `PLANTS` or a `Plant`);
    wiring: how the PLC reaches the drive (`Wiring.PORT` needs `drive.device`);
    rotations: HSC1's source (`job.rotation_source`): by default the plant's drum with the
    emulated drive, and none with a real one;
    actions: scripted HMI actions; None: `DEFAULT_ACTIONS` (initialise, program control, start);
    trace: a path or a trace writer (`plc.trace`), or None for no trace.
    """
    if (wiring is Wiring.PORT) != (drive.device is not None):
        raise ValueError("a real drive (Wiring.PORT) and its serial device go together")
    test_program = program if isinstance(program, TestProgram) else load_program(program)
    prof = load_profile(drive.profile)
    # Before the port opens: a real drive is never written where the profile only guessed a register.
    dmap = DriveMap.from_profile(prof, real_drive=wiring is Wiring.PORT and not drive.emulated)
    tags = tags or TagTable.load(tags_path())
    cycle_ns = round(timing.cycle_ms * 1e6)
    closers: list = []
    emulated = slave = plant_obj = drive_plant = None
    t0 = time.monotonic_ns() if wiring.real_time else 0     # the models' origin; the CPU's time begins at start()
    if wiring is not Wiring.PORT:
        emulated = Drive(prof, watchdog_ms=drive.watchdog_ms, t0_ns=t0)
        slave = RtuSlave(emulated, 1, Faults(drive.faults))
        top_kmh = max(s.speed_kmh for s in test_program.steps) * 1.1 if wiring.real_time else None
        if isinstance(plant, str):
            plant_obj = make_plant(plant, top_kmh, verbose)
        else:
            plant_obj = plant
            if top_kmh is not None and hasattr(plant_obj, "prepare"):
                plant_obj.prepare(top_kmh)
        plant_step_ms = timing.plant_step_ms
        if plant_step_ms is None:
            # The stand-in is exact over any step with a linear ramp: one step per cycle.
            # The suspension plant resolves its own dynamics inside each call (tabulated per
            # revolution, or the kernel at its own step), so 10 ms keeps long runs cheap.
            # An FMU plant says its own (its default experiment's step; None: one cycle).
            if hasattr(plant_obj, "step_ms"):
                plant_step_ms = plant_obj.step_ms or timing.cycle_ms
            else:
                plant_step_ms = timing.cycle_ms if isinstance(plant_obj, StandinPlant) else 10.0
        drive_plant = DrivePlant(emulated, plant_obj, step_ns=round(plant_step_ms * 1e6))
        if hasattr(plant_obj, "close"):     # an FMU plant: its instance and extracted files
            closers.append(plant_obj.close)
    lock = threading.Lock() if wiring.threaded else None
    line = SerialLine(slave, lock) if slave is not None else None
    if wiring is Wiring.PORT:
        link = SerialLink(drive.device, LineFormat())
        closers.append(link.close)
    elif wiring is Wiring.PTY:
        from drive_sim.pty import open_pty_pair
        from drive_sim.server import RtuServer

        pair = open_pty_pair()
        stop = threading.Event()
        server = RtuServer(pair.fd, line)
        thread = threading.Thread(target=server.serve, args=(stop,), name="drive-rtu", daemon=True)
        thread.start()
        link = SerialLink(pair.path, LineFormat())
        closers += [pair.close, lambda: thread.join(timeout=2), stop.set, link.close]
    else:
        link = InProcessLink(line.handle_frame, LineFormat())
    mb_port = Port(link)
    prog = plc_program(dmap, mb_port, test_program)
    try:  # a rotation source or an action (an ActionError is a ValueError) refused: close what is open
        master = _master_on(prog, mb_port)
        source = make_source(rotations, emulated=drive_plant is not None,
                             read_hz=lambda: cpu.read("Drive_Output_Hz"))
        if source is not None:
            closers.append(source.close)
        if drive_plant is not None:
            io = PlantIO(drive_plant, lock=lock, rotations=source)
        else:
            io = FieldIO(source or NoRotations())
        if wiring.real_time:
            clock, config = RealClock(), CPUConfig(min_cycle_ms=max(1, round(timing.cycle_ms)))
        else:
            clock, config = VirtualClock(cycle_ns), CPUConfig()
        cpu = CPU(prog, tags, io, clock, config, trace=trace)
        acts = list(actions) if actions is not None else [parse_at(a) for a in DEFAULT_ACTIONS]
        runner = ActionRunner(cpu, acts, thermocouples=io.thermocouples, line=line)
    except ValueError:
        for close in reversed(closers):
            close()
        raise
    session = Session(cpu=cpu, program=test_program, port=mb_port, io=io, drive=emulated, slave=slave, line=line,
                      rotations=source, plant=plant_obj, drive_plant=drive_plant, runner=runner, master=master,
                      verbose=verbose, wiring=wiring, _closers=closers)
    runner.on_fire = lambda what: session.progress(f"action: {what}")
    return session


def _master_on(program: Program, port: Port) -> Modbus_Master:
    """The program's Modbus_Master on `port` (a network's `master`); a program without one is refused."""
    for net in program.networks:
        master = getattr(net, "master", None)
        if isinstance(master, Modbus_Master) and master.port is port:
            return master
    raise ValueError("the PLC program has no Modbus_Master on the drive's port")


def estimate_duration_s(program: TestProgram, accel_s_per_50hz: float) -> float:
    """PLC time the program needs at its speeds, plus ramps and margin [s]."""
    run = sum(s.rotations / (s.speed_kmh / KMH_PER_DRUM_HZ) for s in program.steps) * program.cycles
    limit_scale = program.count_limit / max(program.total_rotations, 1)
    return run * max(limit_scale, 1.0) + 2 * accel_s_per_50hz * (program.cycles * len(program.steps) + 2) + 10
