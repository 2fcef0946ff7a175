"""`camdrum bench drive`: transactions per second over a pty pair against the wire limit; replies through a USB-like relay.

Method. For each case a fresh emulator (`camdrum drive --pty`, 9600 8N1, zero
turnaround, bus mode) runs in its own process. The master here behaves like a
UART too: it writes each request byte when that byte's stop bit would end on a
9600 Bd line (`server.write_paced`), reads the reply until it is complete, then
keeps t3.5 of silence before the next request. The wire limit is the same cycle
with no software in it: request + reply characters + two t3.5 gaps
(`LineFormat.transaction_ns`). ratio = measured / limit; target >= 0.9.

Behind a USB adapter (issue 23). The same emulator (length framing, the default)
behind `drive_sim.usb_relay.ChunkingRelay`, which delivers both directions in
random chunks of 1-8 bytes with a pause before each chunk: 1-16 ms for
`chunked_good_ratio` (goal >= 0.99), then per pause bucket (1-4, 4-8, 8-16 ms),
and once with `--framing strict` for contrast. `camdrum bench drive` adds the program's
`supervision_detect_ms` (job.supervision_bench: a drive that stops by itself, to the alarm). The master writes each request at
once, as mbpoll does (the relay cuts it up), waits up to 1 s (0.3 s against strict
framing) for the reply's full length, keeps t3.5, and sends the next; a reply is
good when it is whole, its CRC is right and it is no exception. The requests
cycle through FC3 (FREQ_OUT), FC6 (FREQ_SET) and FC16 (a preset).

The emulator's CPU time per transaction is read from /proc (user + system of the
emulator process over the measured window, so it includes its 10 ms model tick),
and, from the emulator's own counters, the CPU spent from a frame's end to its
reply's last byte.

Both ends are ordinary processes scheduled by the OS, and the emulator runs its
default length framing. On a busy machine a reply can be late, and the master times
out after 50 ms, so the ratio falls with the load; the report gives the load
average, the failures, and the median cycle of the transactions that got through
(pacing alone).
"""
from __future__ import annotations

import argparse
import json
import os
import select
import signal
import statistics
import subprocess
import sys
import time
import tty
from pathlib import Path
from typing import Callable

from rig.profile import Role, load_profile
from drive_sim.rtu import read_request, write_multiple_request, write_single_request
from drive_sim.server import write_paced
from drive_sim.usb_relay import ChunkingRelay
from plc.bench import print_figures
from plc.rtu_line import LineFormat, crc_ok, reply_length, sleep_until

REPO = Path(__file__).resolve().parents[1]
LINE = LineFormat(9600, "N", 1)
CHUNK_PAUSES_MS = {"": (1, 16), "_1_4ms": (1, 4), "_4_8ms": (4, 8), "_8_16ms": (8, 16)}
"""Pause ranges of the chunking relay, by the suffix of their figures."""


def _cases() -> dict[str, tuple[str, bytes]]:
    """name -> (profile, request). The NFO map allows one ADI per access and no ADI
    of it has four registers, so the four-register read goes to the flat
    `abb-style` map (control word, reference, status word, actual frequency)."""
    p = load_profile("nfo-sinus")
    addr = lambda role: p.base_address(p.field(role))  # noqa: E731
    return {
        "read1": ("nfo-sinus", read_request(1, addr(Role.output_hz), 1)),
        "read4": ("abb-style", read_request(1, 0, 4)),
        "write1": ("nfo-sinus", write_single_request(1, addr(Role.setpoint_hz), 250)),
    }


def _cpu_ticks(pid: int) -> int:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return int(fields[11]) + int(fields[12])  # utime + stime


def _realtime(pid: int) -> bool:
    """Put a process under SCHED_FIFO (both ends sleep between bytes, so they cannot hog a core)."""
    try:
        os.sched_setscheduler(pid, os.SCHED_FIFO, os.sched_param(10))
        return True
    except (PermissionError, OSError):
        return False


def _start_drive(profile: str, *extra: str) -> subprocess.Popen:
    args = ["--pty", "--profile", profile, "--initial-mode", "bus", "--watchdog-ms", "0",
            "--turnaround-ms", "0", "--baud", str(LINE.baud), "--parity", LINE.parity, *extra]
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.Popen([sys.executable, "-m", "camdrum.cli", "drive", *args], cwd=REPO, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _stop_drive(proc: subprocess.Popen) -> dict:
    """Ctrl-C; the emulator's exit report."""
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=10)
    return json.loads(err.strip().splitlines()[-1])


def _run_case(name: str, profile: str, request: bytes, seconds: float, realtime: bool) -> dict:
    proc = _start_drive(profile)
    try:
        if realtime and not _realtime(proc.pid):
            raise SystemExit("camdrum bench drive: --realtime needs permission for SCHED_FIFO")
        path = proc.stdout.readline().strip()
        fd = os.open(path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        tty.setraw(fd)
        n_reply = reply_length(request[1], int.from_bytes(request[4:6], "big"))
        clock = time.monotonic_ns
        done = failed = 0
        cycles: list[int] = []
        for _ in range(3):  # warm up: imports and first-call costs out of the window
            _transact(fd, request, n_reply, clock(), clock)
        ticks0, t0 = _cpu_ticks(proc.pid), clock()
        next_send = t0
        end = t0 + int(seconds * 1e9)
        while next_send < end:
            last = _transact(fd, request, n_reply, next_send, clock)
            if last is None:
                failed += 1
                last = clock()
            else:
                done += 1
                cycles.append(last + LINE.t35_ns - next_send)
            next_send = last + LINE.t35_ns
        elapsed = next_send - t0
        ticks = _cpu_ticks(proc.pid) - ticks0
        os.close(fd)
    finally:
        report = _stop_drive(proc)
    served = max(report["stats"].get("replies", 0), 1)
    limit = LINE.wire_limit_tx_per_s(len(request), n_reply)
    rate = done * 1e9 / elapsed
    return {
        f"{name}_tx_per_s": round(rate, 2),
        f"{name}_wire_limit_tx_per_s": round(limit, 2),
        f"{name}_ratio": round(rate / limit, 3),
        # the cycle of the transactions that got through: pacing alone, without the lost frames
        f"{name}_median_cycle_ms": round(statistics.median(cycles) / 1e6, 3) if cycles else None,
        f"{name}_wire_cycle_ms": round(LINE.transaction_ns(len(request), n_reply) / 1e6, 3),
        f"{name}_failed": failed,
        f"{name}_voided_t15": report["stats"].get("line_voided_t15", 0),
        f"{name}_bad_crc": report["stats"].get("bad_crc", 0) + report["stats"].get("too_short", 0),
        f"{name}_emulator_cpu_us_per_tx": round(ticks / os.sysconf("SC_CLK_TCK") * 1e6 / max(done, 1), 1),
        f"{name}_emulator_handling_cpu_us_per_tx": round(report["cpu_ns_handling"] / served / 1e3, 1),
    }


def _transact(fd: int, request: bytes, n_reply: int, send_ns: int, clock) -> int | None:
    """One paced request and its complete reply; the moment the reply's last byte arrived, or None."""
    sleep_until(send_ns, clock)
    sent = write_paced(fd, request, LINE.char_ns, send_ns, clock)
    got, last = b"", None
    deadline = sent + 50_000_000  # a reply is due t3.5 after the request; 50 ms is generous
    while len(got) < n_reply:
        left = deadline - clock()
        if left <= 0 or not select.select([fd], [], [], left / 1e9)[0]:
            return None
        try:
            got += os.read(fd, 256)
        except BlockingIOError:
            continue
        last = clock()
    return last if got[1] == request[1] else None


def _chunked_case(suffix: str, pause_ms: tuple[int, int], seconds: float, framing: str = "length") -> dict:
    """Good replies out of sent through the chunking relay with `pause_ms` pauses, for `seconds`."""
    p = load_profile("nfo-sinus")
    addr = lambda role: p.base_address(p.field(role))  # noqa: E731
    requests = [read_request(1, addr(Role.output_hz), 1), write_single_request(1, addr(Role.setpoint_hz), 161),
                write_multiple_request(1, addr(Role.preset_1), [1610])]
    timeout_ns = 1_000_000_000 if framing == "length" else 300_000_000
    proc = _start_drive("nfo-sinus", "--framing", framing)
    sent = good = 0
    try:
        with ChunkingRelay(proc.stdout.readline().strip(), pause_ms=pause_ms, seed=0) as relay:
            fd = os.open(relay.path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
            tty.setraw(fd)
            clock = time.monotonic_ns
            end = clock() + int(seconds * 1e9)
            while clock() < end:
                req = requests[sent % len(requests)]
                sent += 1
                good += _chunked_transact(fd, req, timeout_ns, clock)
            os.close(fd)
    finally:
        report = _stop_drive(proc)
    name = f"chunked{'_strict' if framing == 'strict' else ''}{suffix}"
    stats = report["stats"]
    return {f"{name}_good_ratio": round(good / max(sent, 1), 3), f"{name}_sent": sent, f"{name}_good": good,
            f"{name}_dropped": {k: stats[k] for k in ("too_short", "bad_crc", "line_voided_partial", "line_voided_t15")
                                if stats.get(k)}}


def _chunked_transact(fd: int, request: bytes, timeout_ns: int, clock) -> bool:
    """Write `request` at once, read its reply's full length; True when it came whole, with its CRC, no exception."""
    try:
        while os.read(fd, 256):  # a late reply to the last request is not this one's
            pass
    except BlockingIOError:
        pass
    os.write(fd, request)
    n = reply_length(request[1], int.from_bytes(request[4:6], "big"))
    got, deadline = b"", clock() + timeout_ns
    while len(got) < n and (left := deadline - clock()) > 0:
        if select.select([fd], [], [], left / 1e9)[0]:
            try:
                got += os.read(fd, 256)
            except BlockingIOError:
                continue
    sleep_until(clock() + LINE.t35_ns, clock)
    return len(got) == n and crc_ok(got) and got[1] == request[1]


def main(argv: list[str], extra: Callable[[], dict] | None = None) -> int:
    """`extra()`'s figures (the program's, from a layer above: `camdrum bench drive` adds
    supervision_detect_ms) are merged into the drive's."""
    ap = argparse.ArgumentParser(prog="camdrum bench drive", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--seconds", type=float, default=3.0, help="measuring time per case")
    ap.add_argument("--realtime", action="store_true",
                    help="run master and emulator under SCHED_FIFO, as a soft-PLC host would (needs privilege)")
    args = ap.parse_args(argv)
    # the figures depend on how busy the machine is: both ends are scheduled by the OS
    out: dict = {"baud": LINE.baud, "format": "8N1", "turnaround_ms": 0, "link": "pty",
                 "loadavg_1min": round(os.getloadavg()[0], 2), "realtime": args.realtime}
    if args.realtime and not _realtime(0):
        print("camdrum bench drive: --realtime needs permission for SCHED_FIFO", file=sys.stderr)
        return 2
    for name, (profile, request) in _cases().items():
        out.update(_run_case(name, profile, request, args.seconds, args.realtime))
    out["ratio"] = min(out["read1_ratio"], out["read4_ratio"], out["write1_ratio"])
    for suffix, pause_ms in CHUNK_PAUSES_MS.items():
        out.update(_chunked_case(suffix, pause_ms, args.seconds))
    out.update(_chunked_case("", CHUNK_PAUSES_MS[""], args.seconds, framing="strict"))
    out.update(extra() if extra else {})
    print_figures(out, args.json)
    return 0
