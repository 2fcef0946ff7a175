"""Ctrl-C or SIGTERM in the middle of `camdrum run`: the drive is stopped, the summary printed, the trace whole.

Beside the real bench a technician ends a run with Ctrl-C. A real drive keeps turning on its
last command unless it is told otherwise (its comm-loss watchdog may be off), so the run
command presses the stop button, scans on until the drive has taken the stop, and only
then closes. Checked against a drive in another process, with its watchdog off, and asked
afterwards by an independent master (minimalmodbus).
"""
from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from networks.actions import parse_at
from networks.program import program_factory
from plc.replay import replay

REPO = Path(__file__).resolve().parents[2]
SMODE = 0x0298          # NFO Sinus ADI 35, SMODE: 0 stop, 0x101 run (SPEC §4)
OUTPUT_HZ = 0x0400      # ADI 192, output frequency, 0.1 Hz


def _wait_for(proc: subprocess.Popen, text: str, timeout_s: float = 60.0) -> str:
    """stderr of `proc` until `text` appears (or the time is up, or it exits)."""
    fd, seen, end = proc.stderr.fileno(), b"", time.monotonic() + timeout_s
    while text.encode() not in seen and (left := end - time.monotonic()) > 0:
        if select.select([fd], [], [], left)[0]:
            chunk = os.read(fd, 4096)
            if not chunk:
                break
            seen += chunk
    return seen.decode(errors="replace")


@pytest.mark.subprocess
@pytest.mark.serial
@pytest.mark.realtime
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_run_stops_the_drive_and_keeps_summary_and_trace(tmp_path, io, tags, sig):
    minimalmodbus = pytest.importorskip("minimalmodbus", reason="minimalmodbus is the independent master")
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    drive = subprocess.Popen([sys.executable, "-m", "camdrum.cli", "drive", "--pty", "--watchdog-ms", "0"],
                             cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    prog = tmp_path / "long.yaml"
    prog.write_text("name: long\nsteps:\n  - {speed_kmh: 12, rotations: 1000}\n")
    trace, out = tmp_path / "trace", tmp_path / "s.json"
    try:
        port = io.first_line(drive)
        assert port.startswith("/dev/"), port
        run = subprocess.Popen([sys.executable, "-m", "camdrum.cli", "run", str(prog), "--port", port, "--emulated-drive",
                                "--rotations", "estimate", "--trace", str(trace), "--json", str(out)],
                               cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        try:
            err = _wait_for(run, "step 1 (pass 1)")
            assert "step 1 (pass 1)" in err, err
            time.sleep(1.0)                                  # running: the drive ramps to 16.1 Hz
            run.send_signal(sig)
            stdout, rest = run.communicate(timeout=30)
        finally:
            run.kill()
        err += rest.decode()
        assert run.returncode == 128 + sig, err
        assert "Traceback" not in err and f"interrupted ({sig.name}): stopping the drive" in err
        summary = json.loads(out.read_text())
        assert summary["interrupted"]["drive_stop"] == "acknowledged", summary["interrupted"]
        assert summary["interrupted"]["signal"] == sig.name and summary["ended_by"] == "interrupted"
        assert f"completed: no — interrupted ({sig.name}) at " in stdout.decode()
        assert [s["reason"] for s in summary["stops"]] == ["stop button"]
        assert "the stop to the drive: acknowledged" in stdout.decode() and "modbus:" in stdout.decode()

        inst = minimalmodbus.Instrument(port, 1)            # the drive itself says it was told to stop
        inst.serial.baudrate, inst.serial.timeout = 9600, 1.0
        try:
            assert inst.read_register(SMODE) == 0
            first = inst.read_register(OUTPUT_HZ, 1)
            time.sleep(0.5)
            assert inst.read_register(OUTPUT_HZ, 1) < first   # on its decel ramp
        finally:
            inst.serial.close()
    finally:
        drive.send_signal(signal.SIGINT)
        drive.communicate(timeout=10)
    report = replay(trace, program_factory(str(prog)), tags)    # the trace holds the stop, scan for scan
    assert report.identical, report.difference
    assert report.scans == summary["scans"]


def test_the_stop_of_an_interrupted_run_goes_out_or_says_why_not(h, tags):
    s = h.session(tags, "demo")
    h.start_program(s)
    s.run_for(2)
    assert s.drive.running
    assert s.stop_drive() == "acknowledged" and not s.drive.running
    assert s.observer.stops[-1]["reason"] == "stop button"

    never = h.session(tags, "demo")                   # never initialised: the drive takes no bus commands
    never.run_for(0.5)
    assert never.stop_drive().startswith("refused (STATUS 16#838")

    cut = h.session(tags, "demo", actions=[parse_at(a) for a in ("t=0.1s:press Init", "t=0.4s:press Program",
                                                                 "t=0.7s:press Start", "t=2s:cut cable")])
    cut.run_for(2.5)
    t = cut.elapsed_s
    assert cut.stop_drive(wait_s=4) == "no answer within 4 s"
    assert cut.elapsed_s - t == pytest.approx(4, abs=0.05)
