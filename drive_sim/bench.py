"""`camdrum bench drive`: transactions per second over a pty pair against the wire limit.

Method. For each case a fresh emulator (`camdrum drive --pty`, 9600 8N1, zero
turnaround, bus mode) runs in its own process. The master here behaves like a
UART too: it writes each request byte when that byte's stop bit would end on a
9600 Bd line (`server.write_paced`), reads the reply until it is complete, then
keeps t3.5 of silence before the next request. The wire limit is the same cycle
with no software in it: request + reply characters + two t3.5 gaps
(`LineFormat.transaction_ns`). ratio = measured / limit; target >= 0.9.

The emulator's CPU time per transaction is read from /proc (user + system of the
emulator process over the measured window, so it includes its 10 ms model tick),
and, from the emulator's own counters, the CPU spent from a frame's end to its
reply's last byte.

Both ends are ordinary processes scheduled by the OS. On a busy machine a byte of
the paced request can come late enough to break t1.5 (the emulator then voids the
frame, as the standard says, and the master times out after 50 ms), so the ratio
falls with the load; the report gives the load average, the failures, and the
median cycle of the transactions that got through (pacing alone).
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

from rig.profile import Role, load_profile
from drive_sim.rtu import read_request, write_single_request
from drive_sim.server import write_paced
from plc.bench import print_figures
from plc.rtu_line import LineFormat, reply_length, sleep_until

REPO = Path(__file__).resolve().parents[1]
LINE = LineFormat(9600, "N", 1)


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


def _run_case(name: str, profile: str, request: bytes, seconds: float, realtime: bool) -> dict:
    args = ["--pty", "--profile", profile, "--initial-mode", "bus", "--watchdog-ms", "0",
            "--turnaround-ms", "0", "--baud", str(LINE.baud), "--parity", LINE.parity]
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-m", "camdrum.cli", "drive", *args], cwd=REPO, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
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
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=10)
    report = json.loads(err.strip().splitlines()[-1])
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


def main(argv: list[str]) -> int:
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
    print_figures(out, args.json)
    return 0
