"""Every command in README.md and docs/*.md runs as written (issue 27), each from a fresh folder, each bounded.

The commands are read from the pages themselves: every line of a fenced code block, and every `code span`
of a table row, that starts with `camdrum`, `python -m`, `python tests/` or `mutmut`. Each one found must
have an entry in RUNS (it runs: as written, or with the reviewed substitution given there, which only
shortens what the command shows, or replaces a placeholder such as TRACE or RUN.yaml with a real file), or
in NOT_RUNNABLE (with the reason it cannot run here). A command that appears in the docs and is in neither
table fails `test_every_command_is_run_or_listed`, so a new example cannot go untested.

Each command runs in its own empty temporary folder in which `examples/` and
`drive_sim/` and `data/` are links to the shipped files (the paths the pages use "from this folder"),
and outputs land there. The commands run a few at a time (most of them wait on the real clock or in
subprocesses); commands serving a port share a lock so that two never want the same one.
"""
from __future__ import annotations

import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PAGES = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
PREFIX = re.compile(r"^(camdrum(\s|$)|python -m |python tests/|mutmut(\s|$))")
LINKED = ["examples", "drive_sim", "data"]
WORKERS = 3


def page_commands() -> dict[str, list[str]]:
    """Every command of the pages, and where it is (page:line)."""
    found: dict[str, list[str]] = {}
    for page in PAGES:
        fence = False
        for n, line in enumerate(page.read_text().splitlines(), 1):
            s = line.strip()
            if s.startswith("```"):
                fence = not fence
                continue
            if fence:
                cmds = [re.sub(r"\s+#.*$", "", s).strip()]
            elif s.startswith("|"):
                cmds = [c.strip() for c in re.findall(r"`([^`]+)`", s)]
            else:
                continue
            for cmd in cmds:
                if PREFIX.match(cmd):
                    found.setdefault(cmd, []).append(f"{page.name}:{n}")
    return found


@dataclass
class Run:
    """Run `argv` (None: the command as written) in a fresh folder; it must end within `timeout_s`."""
    argv: str | list[str] | None = None
    timeout_s: float = 120
    rc: tuple[int, ...] = (0,)
    expect: tuple[str, ...] = ()           # each text appears in stdout + stderr
    files: tuple[str, ...] = ()            # each path exists in the folder afterwards
    stdin: str | None = None
    needs: str | None = None               # "trace", "jsonl", "shared", "openssl", "peers"
    why: str = ""                          # why the substitution (reviewed: it only shortens what is shown)
    lock: str = ""                         # commands of one lock (a port) run one at a time


@dataclass
class Serve(Run):
    """A server: it must say `ready` (a regex on stdout + stderr) within `timeout_s`, then end on SIGINT."""
    ready: str = ""
    rc: tuple[int, ...] = (0, 130, -signal.SIGINT)


@dataclass
class Help(Run):
    """A page names a command without its arguments: its --help must work."""
    argv: str | None = None
    expect: tuple[str, ...] = ("usage:",)
    extra: list[str] = field(default_factory=lambda: ["--help"])


T3 = "--timeout 3"      # PLC seconds: the command shows the same, shorter
STANDIN = "--plant standin"
WHY_STANDIN = ("3 s, on the stand-in drum: what the command shows (the JSON, the trace, the doors, real time) is "
               "the same; `camdrum run` and `camdrum hmi` run the suspension model")
DEMO_OK = ("completed: yes",)
HMI = r"camdrum hmi: https?://"
REPLAY = r"camdrum replay: http://"
PTY = r"/dev/pts/\d+"
SCRIPTED = "camdrum run --actions examples/scripted_faults.yaml --timeout 20"
AT = ('camdrum run --at "t=0.1s:press Init" --at "t=0.4s:press Program" --at "t=0.7s:press Start" '
      '--at "t=1s:set TC1_Active=true" --at "t=5s:thermocouple TC1=95" --timeout 8')
TAGS = "Speed_Actual_kmh,HSC1_Count,TC1_C"
SMALL_SWEEP = "examples/sweep.yaml --dry-run"
DYNO = "data/recordings/brfd_friction_damper"     # docs/discovery.md's $B
SHORT_BENCH = "benchmarks: shorter runs of the same figures (the JSON has the same keys)"

RUNS: dict[str, Run | list[Run]] = {
    # README.md
    "camdrum run": Run(expect=DEMO_OK, timeout_s=240),
    "camdrum run --plant standin": Run(expect=DEMO_OK),
    "camdrum run --json summary.json": Run(f"camdrum run --json summary.json {T3} {STANDIN}", rc=(0, 1),
                                           files=("summary.json",), why=WHY_STANDIN),
    "camdrum run --realtime": Run(f"camdrum run --realtime {T3} {STANDIN}", rc=(0, 1), why=WHY_STANDIN),
    "camdrum run --trace-max 2G --trace-keep 7d": Run(f"camdrum run --trace-max 2G --trace-keep 7d {T3} {STANDIN}",
                                                      rc=(0, 1), files=("camdrum-out/trace",), why=WHY_STANDIN),
    SCRIPTED: Run(rc=(0, 1), expect=("stop: comm loss", "stop: temperature")),
    AT: Run(rc=(0, 1), expect=("stop: temperature",)),
    "python tests/program/ladder_mutants.py": Run([sys.executable, str(REPO / "tests/program/ladder_mutants.py"),
                                                    "--list"], why="--list: the mutants without the hours of tests"),
    "camdrum drive --pty": Serve(ready=PTY),
    "camdrum drive --pty -v": Serve(ready=PTY),
    "camdrum drive --pty --watchdog-ms 0": Serve(ready=PTY),
    "camdrum drive --listen 127.0.0.1:5020": Serve(ready=r"socket://127\.0\.0\.1:5020", lock="5020"),
    "camdrum simulate RUN.yaml": Run("camdrum simulate drive_sim/plant/examples/front_fork.yaml --duration 1 --out sim",
                                     why="RUN.yaml: a shipped run; 1 s"),
    "camdrum validate": Help(),
    "camdrum validate DATA.csv --run RUN.yaml --json report.json": Run(
        f"camdrum validate {DYNO}/2Hz36lbtension0.5amplitude.csv --json report.json", files=("report.json",),
        timeout_s=180, why="DATA.csv: a shipped recording (its sidecar conditions.yaml stands for --run)"),
    "camdrum validate DYNO.csv ... --conditions conditions.yaml --json report.json": Run(
        f"camdrum validate {DYNO}/2Hz36lbtension0.5amplitude.csv {DYNO}/2Hz30lbtension0.5amplitude.csv "
        f"--conditions {DYNO}/conditions.yaml --json report.json", files=("report.json",), timeout_s=180,
        why="DYNO.csv ...: two shipped dyno recordings and their conditions"),
    "camdrum hmi": Serve(ready=HMI, lock="8080", timeout_s=180),
    "camdrum hmi --plant standin": Serve(ready=HMI, lock="8080"),
    "camdrum replay TRACE": Serve("camdrum replay {trace}", ready=REPLAY, lock="8081", needs="trace"),
    "camdrum replay TRACE --profile nfo-sinus": Serve("camdrum replay {trace} --profile nfo-sinus", ready=REPLAY,
                                                      lock="8081", needs="trace"),
    "camdrum trace export TRACE --parquet run.parquet --tags A,B": Run(
        f"camdrum trace export {{trace}} --parquet run.parquet --tags {TAGS}", files=("run.parquet",), needs="trace"),
    "camdrum trace info TRACE": Run("camdrum trace info {trace}", expect=("records",), needs="trace"),
    "camdrum bench runtime\\|drive\\|program\\|plant\\|discovery --json": [
        Run("camdrum bench runtime --json --quick", timeout_s=180, why=SHORT_BENCH),
        Run("camdrum bench drive --json --seconds 0.3", timeout_s=180, why=SHORT_BENCH),
        Run("camdrum bench program --json --quick", timeout_s=180, why=SHORT_BENCH),
        Run("camdrum bench plant --json --seconds 0.05", timeout_s=180, why=SHORT_BENCH)],
    # (its fifth, `camdrum bench discovery`, takes over 400 s even shortened: see NOT_RUNNABLE)
    "camdrum bench": Run(expect=("benchmarks:", "runtime", "peers")),
    "camdrum run --s7 1102 --opcua 4840 --comm-config examples/comm.yaml": Run(
        f"camdrum run --s7 1102 --opcua 4840 --comm-config examples/comm.yaml {T3} {STANDIN}", rc=(0, 1), lock="1102",
        expect=("S7 communication on 127.0.0.1:1102", "4840"), why=WHY_STANDIN),
    "camdrum bench comm --json": Run("camdrum bench comm --json --quick", timeout_s=180, why=SHORT_BENCH),
    "camdrum life PROGRAM --run RUN.yaml --json R.json --plots DIR": Run(
        "camdrum life examples/program.yaml --run drive_sim/plant/examples/front_fork.yaml --json R.json --plots DIR",
        files=("R.json", "DIR"), timeout_s=240,
        why="PROGRAM and RUN.yaml: the shipped examples; its 40 km/h step lifts off, so all 9 entry states run"),
    "camdrum sweep SWEEP.yaml [--scheduler tcp://HOST:8786]": Run(f"camdrum sweep {SMALL_SWEEP}", expect=("todo",),
                                                                   why="the shipped sweep; --dry-run lists its 80 "
                                                                       "tasks (a full run: tests/life/test_life_sweep.py)"),
    "camdrum bench life\\|sweep --json": [
        Run("camdrum bench life --json --quick", timeout_s=240, why=SHORT_BENCH),
        Run("camdrum bench sweep --json --configs 1", timeout_s=240, why=SHORT_BENCH)],
    "camdrum bench hmi --json": Run("camdrum bench hmi --json --cycles 1 --flood-seconds 1", timeout_s=180,
                                    why=SHORT_BENCH),
    "camdrum bench peers --json": Run("camdrum bench peers --json --scans 300", needs="peers", timeout_s=180,
                                      why=SHORT_BENCH),
    "python tests/program/reference_traces.py check tests/program/reference": Help(
        [sys.executable, str(REPO / "tests/program/reference_traces.py")],
        why="the whole check is tests/program/test_program_reference_traces.py; here its --help"),
    "python -m job.ladder_figures docs/img/ladder": Run(files=("docs/img/ladder",)),
    # README.md, docs/architecture.md, docs/life.md, docs/hmi.md, docs/runtime.md: a command named in passing
    "camdrum": Help(), "camdrum life": Help(), "camdrum sweep": Help(), "camdrum replay": Help(), "camdrum trace info": Help(),
    "camdrum trace export --parquet": Help("camdrum trace export"), "camdrum bench runtime": Help(),
    "camdrum bench hmi": Help(), "camdrum bench life": Help(), "camdrum bench sweep": Help(),
    "camdrum bench peers": Help(),
    # docs/comm.md
    "camdrum hmi --s7 --opcua --comm-config examples/comm.yaml": Serve(
        f"camdrum hmi --s7 --opcua --comm-config examples/comm.yaml {STANDIN}", ready=HMI, lock="8080",
        why=WHY_STANDIN),
    "camdrum run --opcua 4840 --lab": Run(f"camdrum run --opcua 4840 --lab {T3} {STANDIN}", rc=(0, 1), lock="1102",
                                          why=WHY_STANDIN),
    # docs/discovery.md
    "python -m discovery.figures": Help(why="the figures run the whole discovery suite (minutes); its --help"),
    "camdrum validate $B/2Hz36lbtension0.5amplitude.csv --json b36.json --report b36.md --plots b36_plots": Run(
        f"camdrum validate {DYNO}/2Hz36lbtension0.5amplitude.csv --json b36.json --report b36.md --plots b36_plots",
        files=("b36.json", "b36.md", "b36_plots"), timeout_s=180),
    "camdrum validate $B/2Hz30lbtension0.5amplitude.csv --json b30.json": Run(
        f"camdrum validate {DYNO}/2Hz30lbtension0.5amplitude.csv --json b30.json", files=("b30.json",),
        timeout_s=180),
    "camdrum validate $B/2Hz36lbtension0.5amplitude.csv $B/2Hz30lbtension0.5amplitude.csv --json both.json": Run(
        f"camdrum validate {DYNO}/2Hz36lbtension0.5amplitude.csv {DYNO}/2Hz30lbtension0.5amplitude.csv "
        "--json both.json", files=("both.json",), timeout_s=180),
    # docs/hmi.md
    "camdrum hmi --lab --host 0.0.0.0 --tls-cert C --tls-key K": Serve(
        f"camdrum hmi --lab --host 127.0.0.1 --tls-cert hmi.crt --tls-key hmi.key {STANDIN}", ready=HMI, lock="8080",
        needs="openssl", why="C, K: a certificate made here; loopback only in the suite; " + WHY_STANDIN),
    "camdrum hmi --trace run.jsonl --lab": Serve("camdrum hmi --trace {jsonl} --lab", ready=HMI, lock="8080",
                                                 needs="jsonl"),
    "camdrum replay run.jsonl": Serve("camdrum replay {jsonl}", ready=REPLAY, lock="8081", needs="jsonl"),
    "python -m hmi.screenshots": Help(why="a real run and headless Chromium for a minute; its --help"),
    "camdrum hmi --config hmi_users.yaml --add-user olle --role operator": Run(
        "camdrum hmi --config hmi_users.yaml --add-user olle --role operator --password-stdin",
        stdin="a long enough password\n", files=("hmi_users.yaml",), why="the password on stdin, not a terminal"),
    "camdrum hmi --lab --host 0.0.0.0 --port 8443 --tls-cert hmi.crt --tls-key hmi.key --config lab_users.yaml": Serve(
        "camdrum hmi --lab --host 127.0.0.1 --port 8443 --tls-cert hmi.crt --tls-key hmi.key --config lab_users.yaml "
        f"{STANDIN}", ready=HMI, lock="8443", needs="openssl", why="loopback only in the suite; " + WHY_STANDIN),
    # docs/life.md
    "camdrum life front_fork --run drive_sim/plant/examples/front_fork.yaml --json life.json --plots life_plots": Run(
        files=("life.json", "life_plots"), timeout_s=180),
    "camdrum life demo": Run(timeout_s=180),
    "camdrum life demo --durability examples/durability.yaml --export durability_out": Run(
        files=("durability_out/cycles.csv", "durability_out/matrices.csv", "durability_out/histories.csv"),
        timeout_s=180),
    "camdrum life my_program.yaml --run my_fork.yaml --settings my_life.yaml --compare": Run(
        "camdrum life examples/program.yaml --run drive_sim/plant/examples/front_fork.yaml "
        "--settings examples/life_settings.yaml --compare", timeout_s=360, why="my_*: the shipped examples"),
    "camdrum sweep my_sweep.yaml": Run(f"camdrum sweep {SMALL_SWEEP}", expect=("todo",),
                                       why="the shipped sweep; --dry-run lists its tasks"),
    "camdrum bench life --json": Run("camdrum bench life --json --quick", timeout_s=240, why=SHORT_BENCH),
    "camdrum bench sweep --json": Run("camdrum bench sweep --json --configs 1", timeout_s=240, why=SHORT_BENCH),
    # docs/plant.md
    "camdrum simulate drive_sim/plant/examples/front_fork.yaml --duration 3 --out sim_ff": Run(files=("sim_ff",)),
    "camdrum bench plant --json": Run("camdrum bench plant --json --seconds 0.05", timeout_s=180, why=SHORT_BENCH),
    "python -m drive_sim.plant.figures docs/img": Run(files=("docs/img",), timeout_s=240),
    # docs/runtime.md
    "camdrum bench runtime [--json] [--quick]": Run("camdrum bench runtime --json --quick", timeout_s=180),
    # docs/cosim.md (and README.md)
    "camdrum fmu export drive_sim/plant/examples/quarter_car.yaml -o suspension.fmu": Run(
        files=("suspension.fmu",), expect=("no problems",), timeout_s=180),
    "camdrum fmu export RUN.yaml -o suspension.fmu": Run(
        "camdrum fmu export drive_sim/plant/examples/front_fork.yaml -o suspension.fmu", files=("suspension.fmu",),
        timeout_s=180, why="RUN.yaml: a shipped run"),
    "python -m pythonfmu build -f examples/fmu/quarter_car_fmu.py": Run(files=("QuarterCar.fmu",), timeout_s=180),
    "camdrum bench cosim --json": Run("camdrum bench cosim --json --quick", timeout_s=240, why=SHORT_BENCH),
}

PROBE = "a real drive on a serial port (tests/drive/test_drive_probe.py probes the emulated drive and modbus-tk's slave)"
FMU_FIRST = ("needs the FMU that the command before it writes (each command runs in its own fresh folder): "
             "tests/cosim/test_cosim_fmu.py and test_cosim_example_fmu.py build it and run the same")
NOT_RUNNABLE: dict[str, str] = {
    "camdrum fmu check suspension.fmu": FMU_FIRST,
    "camdrum run --plant fmu:suspension.fmu --timeout 20": FMU_FIRST,
    "camdrum run --plant fmu:QuarterCar.fmu --fmu-map examples/fmu/quarter_car_map.yaml": FMU_FIRST,
    "camdrum run --plant fmu:MODEL.fmu --fmu-map map.yaml": FMU_FIRST,
    "camdrum run --port /dev/ttyUSB0 --profile nfo-sinus": "a real drive on /dev/ttyUSB0 (the same path against "
                                                           "the emulated drive on a pty: test_program_real_port.py)",
    "camdrum run --port /dev/ttyUSB0 --rotations modbus:tcp://HOST:502:1:30001": "a real drive and a Modbus I/O module "
                                                                                  "on another host",
    "camdrum run front_fork --port /dev/ttyUSB0 --rotations modbus:tcp://192.168.0.20:502:1:30001":
        "a real drive and an I/O module on the lab network",
    "camdrum run front_fork --port /dev/ttyUSB0 --rotations modbus:/dev/ttyUSB1:3:10001": "two real serial ports",
    "camdrum run front_fork --port /dev/ttyUSB0 --rotations estimate": "a real drive on /dev/ttyUSB0",
    "camdrum drive --port /dev/ttyUSB0 --baud 9600 --parity N --id 1 --profile nfo-sinus": "a real serial port",
    "camdrum drive --port socket://host:port": "a TCP byte stream on another host (socket:// to a local listener: "
                                               "test_drive_cli.py::test_port_socket_url_connects_out_and_injects_faults)",
    "camdrum hmi --drive /dev/ttyUSB0": "a real drive on /dev/ttyUSB0",
    "camdrum validate ../shared/data/damper_dyno/*.csv --json r.json": "the whole dyno table of shared/, about a "
        "minute of CPU: tests/discovery/test_discovery_real_recordings.py reads the same files",
    "camdrum bench discovery --no-independent --json": "the kernel suite: over 400 s on 2 cores even with "
        "--per-effect 1 --duration 5 (tests/discovery/ test the same validation on its cases)",
    "camdrum bench discovery --independent-only": "the independent suite: 46 fixed cases from two truth models, "
        "over 10 minutes on 2 cores (tests/discovery/ test its rules on a few cases)",
    "camdrum bench discovery --independent-only --json": "the independent suite: 46 fixed cases from two truth models, "
        "over 10 minutes on 2 cores",
    "mutmut run": "hours of mutation testing, run by hand (docs/program.md); mutmut is not in the test extra",
    "mutmut results": "reads the results of a finished `mutmut run`",
    "camdrum sweep my_sweep.yaml --scheduler tcp://10.1.2.3:8786": "a Dask scheduler on another host",
    "camdrum sweep my_sweep.yaml --scheduler tcp://HEAD:8786": "a Dask scheduler on another host",
    "camdrum run [PROGRAM] [--json FILE] [--trace FILE | --no-trace] [--realtime | --port DEV]": "a synopsis of the "
        "options, not a command; its forms run above",
    "camdrum validate DATA.csv [MORE.csv ...] [--run RUN.yaml] --json REPORT.json [--plots DIR] [--report REPORT.md]":
        "a synopsis; its forms run above (docs/discovery.md's validate commands)",
    "camdrum bench discovery [--json] [--per-effect 2] [--duration 10] [--rate 1000] [--independent-only | "
    "--no-independent]": "a synopsis; its forms run above",
    "python -m discovery.figures [docs/img] [--bench-cases CASES.json]": "a synopsis; `python -m discovery.figures` "
                                                                          "is above",
    "camdrum probe --port /dev/ttyUSB0 [--profile P] [--write-test] [--json probe.json]": "a synopsis; " + PROBE,
    "camdrum probe --port /dev/ttyUSB0 [--profile my-drive.yaml] [--id 1] [--json probe.json]": "a synopsis; " + PROBE,
    "camdrum probe --port /dev/ttyUSB0@19200 --parity E": PROBE,
    "camdrum probe --port /dev/ttyUSB0 --write-test": PROBE,
    "camdrum probe --port tcp://gateway:502": "a Modbus TCP gateway in front of a real drive",
    "camdrum run --port": "a fragment of prose naming the option, not a command",
    "camdrum validate --json": "a fragment of prose naming the option, not a command",
}


def _needs(what: str | None, trace_files) -> dict[str, str]:
    """Placeholders' values, or skip where what the command needs is missing here."""
    if what is None:
        return {}
    if what == "shared":
        shared = next((p / "shared" for p in REPO.parents if (p / "shared" / "data" / "damper_dyno").is_dir()), None)
        if "CAMDRUM_SHARED" in os.environ:
            shared = Path(os.environ["CAMDRUM_SHARED"])
        if shared is None or not (shared / "data" / "damper_dyno").is_dir():
            pytest.skip("real dyno recordings not found (shared/data/damper_dyno; set CAMDRUM_SHARED)")
        return {"shared": str(shared)}
    if what == "openssl" and shutil.which("openssl") is None:
        pytest.skip("openssl is not installed to make a certificate")
    if what == "peers":
        pytest.importorskip("awlsim", reason="awlsim is an optional peer: pip install '.[peers]'")
        pytest.importorskip("pyrung", reason="pyrung is an optional peer: pip install '.[peers]'")
    if what in ("trace", "jsonl"):
        return trace_files()
    return {}


def _camdrum() -> str:
    here = Path(sys.executable).parent / "camdrum"
    return str(here) if here.exists() else (shutil.which("camdrum") or "camdrum")


def _argv(spec: Run, written: str, values: dict[str, str]) -> list[str]:
    argv = spec.argv if spec.argv is not None else written
    if isinstance(spec, Help) and isinstance(argv, str) and spec.argv is None:
        argv = written
    words = shlex.split(argv.format(**values)) if isinstance(argv, str) else list(argv)
    if isinstance(spec, Help):
        words += spec.extra
    if words[0] == "camdrum":
        words[0] = _camdrum()
    elif words[0] == "python":
        words[0] = sys.executable
    return words


def _fresh_folder(path: Path, needs: str | None) -> Path:
    path.mkdir(parents=True)
    for rel in LINKED:
        (path / rel).parent.mkdir(parents=True, exist_ok=True)
        (path / rel).symlink_to(REPO / rel)
    if needs == "openssl":
        subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1", "-subj",
                        "/CN=127.0.0.1", "-keyout", str(path / "hmi.key"), "-out", str(path / "hmi.crt")],
                       check=True, capture_output=True, timeout=60)
    return path


_LOCKS: dict[str, threading.Lock] = {}
_LOCKS_GUARD = threading.Lock()


def _lock(name: str) -> threading.Lock:
    with _LOCKS_GUARD:
        return _LOCKS.setdefault(name, threading.Lock())


@dataclass
class Outcome:
    argv: list[str]
    rc: int | None
    out: str
    folder: Path
    seconds: float
    problem: str = ""


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONUNBUFFERED": "1", "CAMDRUM_NO_BROWSER": "1"}


def execute(spec: Run, argv: list[str], folder: Path) -> Outcome:
    """Run one command in `folder` with its bound; a server until it is ready, then SIGINT."""
    lock = _lock(spec.lock or f"own:{id(spec)}")
    with lock:
        t0 = time.monotonic()
        log = folder / ".output"
        with open(log, "wb") as sink:
            proc = subprocess.Popen(argv, cwd=folder, env=_env(), stdout=sink, stderr=subprocess.STDOUT,
                                    stdin=subprocess.PIPE if spec.stdin is not None else subprocess.DEVNULL,
                                    start_new_session=True)
            problem = ""
            try:
                if spec.stdin is not None:
                    proc.stdin.write(spec.stdin.encode())
                    proc.stdin.close()
                if isinstance(spec, Serve):
                    end = time.monotonic() + spec.timeout_s
                    while not re.search(spec.ready, log.read_text(errors="replace")):
                        if proc.poll() is not None:
                            problem = f"ended (exit {proc.returncode}) before it was ready"
                            break
                        if time.monotonic() > end:
                            problem = f"not ready within {spec.timeout_s:.0f} s"
                            break
                        time.sleep(0.2)
                    if proc.poll() is None:
                        proc.send_signal(signal.SIGINT)
                    try:
                        proc.wait(timeout=30)
                    except subprocess.TimeoutExpired:
                        problem = problem or "did not end within 30 s of SIGINT"
                else:
                    try:
                        proc.wait(timeout=spec.timeout_s)
                    except subprocess.TimeoutExpired:
                        problem = f"did not end within {spec.timeout_s:.0f} s"
            finally:
                if proc.poll() is None:
                    os.killpg(proc.pid, signal.SIGKILL)
                    proc.wait(timeout=10)
        return Outcome(argv, proc.returncode, log.read_text(errors="replace"), folder, time.monotonic() - t0, problem)


def _cases() -> list[tuple[str, int, Run]]:
    cases = []
    for written, spec in RUNS.items():
        specs = spec if isinstance(spec, list) else [spec]
        cases += [(written, k, s) for k, s in enumerate(specs)]
    return cases


CASES = _cases()


@pytest.fixture(scope="module")
def trace_files(tmp_path_factory):
    """A short trace (compact and JSON Lines) for the commands that read TRACE or run.jsonl."""
    made: dict[str, str] = {}
    guard = threading.Lock()

    def get() -> dict[str, str]:
        with guard:
            if not made:
                d = tmp_path_factory.mktemp("example-trace")
                for flag, name in (("trace", "trace"), ("jsonl", "run.jsonl")):
                    done = subprocess.run([_camdrum(), "run", "--plant", "standin", "--timeout", "5", "-q",
                                           "--trace", str(d / name)], cwd=d, env=_env(), capture_output=True,
                                          text=True, timeout=120)
                    assert (d / name).exists(), done.stderr[-2000:]
                    made[flag] = str(d / name)
            return dict(made)
    return get


@pytest.fixture(scope="module")
def outcomes(request, tmp_path_factory, trace_files):
    """Every case's outcome (or the reason it is skipped), the commands run a few at a time."""
    root = tmp_path_factory.mktemp("examples")
    results: dict[tuple[str, int], Outcome | str] = {}

    def one(i: int, written: str, k: int, spec: Run):
        try:
            values = _needs(spec.needs, trace_files)
        except pytest.skip.Exception as exc:
            return (written, k), f"skip: {exc}"
        folder = _fresh_folder(root / f"c{i:02d}", spec.needs)
        return (written, k), execute(spec, _argv(spec, written, values), folder)

    # A command two pages give alike (after substitution) runs once; both entries read its outcome.
    first: dict[tuple, int] = {}
    same: dict[int, int] = {}
    for i, (written, k, spec) in enumerate(CASES):
        key = (type(spec).__name__, str(spec.argv if spec.argv is not None else written), spec.expect, spec.files)
        if key in first:
            same[i] = first[key]
        else:
            first[key] = i
    t0 = time.monotonic()
    with ThreadPoolExecutor(WORKERS) as pool:
        todo = [(i, *CASES[i]) for i in first.values()]
        for key, result in pool.map(lambda c: one(*c), todo):
            results[key] = result
    for i, j in same.items():
        results[CASES[i][:2]] = results[CASES[j][:2]]
    ran = {k: r for k, r in results.items() if isinstance(r, Outcome)}
    request.config.camdrum_example_timings = (time.monotonic() - t0, sorted(((r.seconds, shlex.join(r.argv[1:])[:90])
                                                                     for r in ran.values()), reverse=True))
    return results


def test_every_command_is_run_or_listed():
    found = page_commands()
    unknown = {c: w for c, w in found.items() if c not in RUNS and c not in NOT_RUNNABLE}
    assert not unknown, ("commands in the README or docs that tests/test_examples.py neither runs nor lists as not "
                         f"runnable (add each to RUNS or NOT_RUNNABLE): {unknown}")
    stale = sorted(c for c in [*RUNS, *NOT_RUNNABLE] if c not in found)
    assert not stale, f"entries for commands no page has any more: {stale}"
    assert not set(RUNS) & set(NOT_RUNNABLE)
    for reason in NOT_RUNNABLE.values():
        assert len(reason) > 10


@pytest.mark.timeout(1500)
@pytest.mark.parametrize("written, k, spec", CASES, ids=[f"{w[:60]}#{k}" for w, k, _ in CASES])
def test_the_command_runs_as_written(outcomes, written, k, spec):
    result = outcomes[(written, k)]
    if isinstance(result, str):
        pytest.skip(result.removeprefix("skip: "))
    tail = result.out[-3000:]
    shown = f"{shlex.join(result.argv)} in {result.folder} ({result.seconds:.1f} s)"
    assert not result.problem, f"{shown}: {result.problem}\n{tail}"
    assert result.rc in spec.rc, f"{shown}: exit {result.rc}, expected {spec.rc}\n{tail}"
    assert "Traceback" not in result.out, f"{shown}\n{tail}"
    for text in spec.expect:
        assert text in result.out, f"{shown}: {text!r} not in its output\n{tail}"
    for name in spec.files:
        assert (result.folder / name).exists(), f"{shown}: wrote no {name}\n{tail}"
    if isinstance(spec, Serve) and spec.ready:
        assert re.search(spec.ready, result.out)


def test_camdrum_bench_lists_every_benchmark_and_refuses_an_unknown_one(capsys):
    from camdrum.cli import BENCHES, main

    assert main(["bench"]) == 0
    out = capsys.readouterr().out
    assert all(any(line.split()[:1] == [name] for line in out.splitlines()) for name in BENCHES)
    assert main(["bench", "nope"]) == 2
    assert "unknown benchmark 'nope'" in capsys.readouterr().err


def test_the_examples_named_by_the_pages_are_shipped():
    for name in ("comm.yaml", "sweep.yaml", "program.yaml", "scripted_faults.yaml", "life_settings.yaml"):
        assert (REPO / "examples" / name).is_file(), name
