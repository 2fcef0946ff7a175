"""`camdrum drive`: serve the emulated drive as a Modbus RTU slave.

  camdrum drive --pty                       # prints the Modbus master's pty path first
  camdrum drive --port /dev/ttyUSB0 --baud 9600 --parity N --id 1 --profile nfo-sinus
  camdrum drive --port socket://127.0.0.1:5020   # connect to a TCP byte stream
  camdrum drive --listen 127.0.0.1:5020          # or accept one (masters use socket://)
  camdrum drive --pty --engine pymodbus          # pymodbus's own server and datastore (no pacing)
  camdrum drive --port /dev/ttyS0 --framing strict   # t1.5/t3.5 framing, for a true UART

The first line on stderr says how requests are framed: by their length (the default,
right behind a USB adapter) or strictly by t1.5/t3.5. On exit (Ctrl-C, SIGTERM, peer gone) one JSON line of counters goes to stderr.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import logging
import os
import signal
import socket
import sys
import threading
import time
from pathlib import Path

from pydantic import ValidationError

from drive_sim.coupling import DrivePlant
from drive_sim.drive import Drive
from drive_sim.faults import FaultConfig, Faults, FaultKind
from drive_sim.inertial_load import InertialLoad
from rig.profile import load_profile
from rig.yamlconfig import ConfigError, validate_yaml
from drive_sim.pty import open_pty_pair
from drive_sim.pymodbus_engine import PtyCable, PymodbusDrive, serve
from drive_sim.server import FRAME_TIMEOUT_NS, FRAMINGS, RtuServer
from drive_sim.slave import RtuSlave
from plc.rtu_line import LineFormat


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="camdrum drive", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    where = ap.add_mutually_exclusive_group(required=True)
    where.add_argument("--pty", action="store_true", help="create a pseudo-terminal pair; print the master's path")
    where.add_argument("--port", help="serial device path, or socket://HOST:PORT to connect to")
    where.add_argument("--listen", metavar="HOST:PORT", help="accept TCP connections carrying raw RTU bytes")
    ap.add_argument("--baud", type=int, default=9600)
    ap.add_argument("--parity", choices="NEO", default="N")
    ap.add_argument("--stopbits", type=int, choices=(1, 2), default=1)
    ap.add_argument("--id", type=int, default=1, dest="slave_id", help="slave id 1..247")
    ap.add_argument("--profile", default="nfo-sinus", help="profile name or YAML path")
    ap.add_argument("--turnaround-ms", type=float, default=0.0, help="extra delay before replying")
    ap.add_argument("--watchdog-ms", type=int, default=1000, help="comm-loss watchdog, 0 = off")
    ap.add_argument("--initial-mode", choices=("local", "bus"), default="local")
    ap.add_argument("--knob-hz", type=float, default=0.0, help="position of the manual knob [Hz]")
    ap.add_argument("--framing", choices=FRAMINGS, default="length",
                    help="length: a request ends when its announced length is in (behind a USB adapter, "
                         "which delivers bytes in chunks 1-16 ms apart); strict: t3.5 ends a frame and a gap "
                         "> t1.5 voids it (a true UART)")
    ap.add_argument("--frame-timeout-ms", type=float, default=FRAME_TIMEOUT_NS / 1e6,
                    help="length framing: drop a frame whose rest has not come this long after its last byte")
    ap.add_argument("--t15-slack-ms", type=float, default=1.0,
                    help="strict framing: void a frame on an idle gap > t1.5 + this (OS jitter allowance; 0 = strict)")
    ap.add_argument("--faults", type=Path, help="YAML file of fault settings (see docs/drive.md)")
    for kind in FaultKind:
        ap.add_argument(f"--fault-{kind.value.replace('_', '-')}", type=float, metavar="P",
                        help=f"probability of {kind.value} per reply")
    ap.add_argument("--late-ms", type=float, help="delay of a late reply")
    ap.add_argument("--exception-code", type=int, help="code of an injected exception reply")
    ap.add_argument("--fault-seed", type=int, help="seed of the fault draws")
    ap.add_argument("-v", "--verbose", action="store_true", help="log each request and reply, in hex and decoded")
    ap.add_argument("--engine", choices=("paced", "pymodbus"), default="paced",
                    help="paced: our line layer (t1.5/t3.5, character pacing, faults); "
                         "pymodbus: pymodbus's server and datastore (see docs/drive.md)")
    return ap


def fault_config(args: argparse.Namespace) -> FaultConfig:
    """Faults from --faults FILE (same keys as FaultConfig), overridden by the command-line options."""
    if args.faults:
        try:
            text = args.faults.read_text(encoding="utf-8")
        except OSError as exc:
            raise ConfigError(f"cannot read: {exc.strerror or exc}", str(args.faults)) from None
    base = validate_yaml(FaultConfig, text, str(args.faults)) if args.faults else FaultConfig()
    overrides = {kind.value: getattr(args, f"fault_{kind.value}") for kind in FaultKind}
    overrides |= {"late_ms": args.late_ms, "exception_code": args.exception_code, "seed": args.fault_seed}
    overrides = {k: v for k, v in overrides.items() if v is not None}
    try:
        return FaultConfig.model_validate(base.model_dump() | overrides)
    except ValidationError as exc:
        err = exc.errors()[0]
        field = ".".join(map(str, err["loc"])) or "<faults>"
        raise ValueError(f"fault options: {field}: {err['msg'].removeprefix('Value error, ')}") from None


def framing_report(args: argparse.Namespace, line: LineFormat) -> tuple[dict, str]:
    """The receiver's mode and its setting (for the exit report), and one sentence saying so (printed first)."""
    t35_ms = line.t35_ns / 1e6
    if args.framing == "length":
        timeout_ms = max(args.frame_timeout_ms, t35_ms)
        return {"mode": "length", "frame_timeout_ms": timeout_ms}, (
            f"framing length: a request ends when its announced length is in (its rest waited for {timeout_ms:g} ms), "
            f"else after t3.5 = {t35_ms:.3f} ms of silence; gaps inside a frame are not checked "
            "(--framing strict for a true UART)")
    void_ms = line.t15_ns / 1e6 + args.t15_slack_ms
    return {"mode": "strict", "t15_slack_ms": args.t15_slack_ms}, (
        f"framing strict: t3.5 = {t35_ms:.3f} ms of silence ends a frame, an idle gap > t1.5 + "
        f"{args.t15_slack_ms:g} ms = {void_ms:.3f} ms voids it (a true UART; behind a USB adapter use --framing length)")


def host_port(text: str, option: str) -> tuple[str, int]:
    """HOST:PORT (HOST may be empty: 127.0.0.1) of a TCP option, or a ValueError naming the option."""
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit() or int(port) > 65535:
        raise ValueError(f"{option}: expected HOST:PORT with a port 0..65535, got {text!r}")
    return host or "127.0.0.1", int(port)


def main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(asctime)s.%(msecs)03d %(message)s", datefmt="%H:%M:%S", stream=sys.stderr)
    clock = time.monotonic_ns
    try:
        profile = load_profile(args.profile)
        faults = Faults(fault_config(args))
        line = LineFormat(args.baud, args.parity, args.stopbits)
        tcp = host_port(args.listen, "--listen") if args.listen else None
        if args.port and args.port.startswith("socket://"):
            tcp = host_port(args.port.removeprefix("socket://"), "--port socket://HOST:PORT")
        drive = Drive(profile, watchdog_ms=args.watchdog_ms, initial_mode=args.initial_mode, t0_ns=clock())
    except (ConfigError, ValueError) as exc:
        print(f"camdrum drive: {exc}", file=sys.stderr)
        return 2
    if min(args.turnaround_ms, args.t15_slack_ms, args.frame_timeout_ms) < 0:
        print("camdrum drive: --turnaround-ms, --t15-slack-ms and --frame-timeout-ms must be >= 0", file=sys.stderr)
        return 2
    drive.set_knob(args.knob_hz, run=args.knob_hz != 0)
    model = DrivePlant(drive, InertialLoad(t0_ns=drive.t_ns))
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    if args.engine == "pymodbus":
        return _serve_pymodbus(args, drive, model, line, stop, tcp)
    try:
        slave = RtuSlave(drive, args.slave_id, faults, turnaround_ns=round(args.turnaround_ms * 1e6))
    except ValueError as exc:
        print(f"camdrum drive: {exc}", file=sys.stderr)
        return 2

    framing, says = framing_report(args, line)

    def serve(fd: int) -> RtuServer:
        server = RtuServer(fd, slave, line, model, clock=clock, framing=args.framing,
                           t15_slack_ns=round(args.t15_slack_ms * 1e6),
                           frame_timeout_ns=round(args.frame_timeout_ms * 1e6), verbose=args.verbose)
        server.serve(stop)
        return server

    servers: list[RtuServer] = []
    with contextlib.ExitStack() as opened:
        try:  # what the options name must open: otherwise it is the user's to fix (exit 2)
            if args.pty:
                pair = open_pty_pair()
                opened.callback(pair.close)
                fd = pair.fd
            elif args.listen:
                listener = opened.enter_context(socket.create_server(tcp))
            elif tcp is not None:
                conn = opened.enter_context(socket.create_connection(tcp))
                conn.setblocking(False)
                fd = conn.fileno()
            else:
                import serial  # pyserial sets baud and character format on a real port

                ser = opened.enter_context(serial.Serial(args.port, **line.serial_kwargs(), timeout=0))
                os.set_blocking(ser.fileno(), False)
                fd = ser.fileno()
        except (OSError, ValueError) as exc:
            where = args.port or (f"--listen {args.listen}" if args.listen else "a pty pair")
            print(f"camdrum drive: cannot open {where}: {getattr(exc, 'strerror', None) or exc}", file=sys.stderr)
            return 2
        print(f"camdrum drive: {says}", file=sys.stderr, flush=True)  # the line is open: say how it is read
        try:
            if args.listen:
                h, p = listener.getsockname()[:2]
                print(f"socket://{h}:{p}", flush=True)
                listener.settimeout(0.2)
                while not stop.is_set():
                    try:
                        conn, _ = listener.accept()
                    except TimeoutError:
                        continue
                    with conn:
                        conn.setblocking(False)
                        servers.append(serve(conn.fileno()))
            else:
                if args.pty:
                    print(pair.path, flush=True)
                servers.append(serve(fd))
        except (OSError, ValueError) as exc:  # the line went away while serving
            print(f"camdrum drive: {exc}", file=sys.stderr)
            return 1
        finally:
            totals: dict[str, int] = dict(slave.stats)
            for s in servers:
                for k, v in s.stats.items():
                    totals[f"line_{k}"] = totals.get(f"line_{k}", 0) + v
            report = {"framing": framing,
                      "stats": totals, "faults": dict(faults.counts),
                      "cpu_ns_handling": sum(s.cpu_ns for s in servers), "cpu_ns_process": time.process_time_ns()}
            print(json.dumps(report), file=sys.stderr, flush=True)
    return 0


def _serve_pymodbus(args: argparse.Namespace, drive: Drive, model: DrivePlant, line: LineFormat,
                    stop: threading.Event, tcp: tuple[str, int] | None) -> int:
    """`--engine pymodbus`: the same drive behind pymodbus's ModbusSerialServer."""
    paced_only = [opt for opt, given in (
        ("--turnaround-ms", args.turnaround_ms != 0),
        ("--framing strict", args.framing == "strict"),
        ("--faults/--fault-*", args.faults is not None or any(getattr(args, f"fault_{k.value}") for k in FaultKind)),
        ("--port socket://", bool(args.port and args.port.startswith("socket://"))),
    ) if given]
    if paced_only:
        print(f"camdrum drive: {', '.join(paced_only)}: not available with --engine pymodbus "
              "(for TCP use --listen, where pymodbus's server listens)", file=sys.stderr)
        return 2
    try:
        engine = PymodbusDrive(drive, model, args.slave_id, verbose=args.verbose)
    except ValueError as exc:
        print(f"camdrum drive: {exc}", file=sys.stderr)
        return 2

    def ready(address: str) -> None:
        print("camdrum drive: framing by pymodbus's RTU framer (by length, hunting byte by byte; no t1.5/t3.5)",
              file=sys.stderr, flush=True)
        print(address, flush=True)

    try:
        if args.pty:
            cable = PtyCable.open()
            try:
                serve(engine, cable.drive_path, line, stop, ready, cable)
            finally:
                cable.close()
        elif args.listen:
            serve(engine, f"socket://{tcp[0]}:{tcp[1]}", line, stop, ready)
        else:
            serve(engine, args.port, line, stop, ready)
    except (OSError, ValueError) as exc:
        print(f"camdrum drive: {exc}", file=sys.stderr)
        return 1
    finally:
        report = {"engine": "pymodbus", "framing": {"mode": "pymodbus"}, "stats": dict(engine.stats), "cpu_ns_process": time.process_time_ns()}
        print(json.dumps(report), file=sys.stderr, flush=True)
    return 0
