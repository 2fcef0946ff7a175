"""A clean start in real time (issue 23 item 2): the CPU's time begins when the program is ready to scan,
after the plant's tables, the communication doors and the link are up, so no start-up work is charged to
a cycle; a first cycle that overruns for a real reason still goes to STOP."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from job.session import Timing, Wiring

REPO = Path(__file__).resolve().parents[2]
MAX_CYCLE_NS = 150_000_000
"""The CPU's maximum cycle time (S7-1200 default): beyond it OB80, beyond twice it STOP."""

pytestmark = [pytest.mark.serial, pytest.mark.realtime]


def test_start_up_work_is_not_charged_to_the_first_cycle(h, tags):
    """1.5 s of doors coming up between the build and the start, then the ladder networks' compilation at
    STARTUP: the drive and the plant are brought to the CPU's start at rest, and the first cycle is short."""
    s = h.session(tags, "demo", wiring=Wiring.PTY, timing=Timing(cycle_ms=10.0))
    try:
        time.sleep(1.5)
        assert s.elapsed_s == 0.0                     # PLC time has not begun
        s.start()
        assert s.t0_ns == s.cpu.started_ns == s.drive.t_ns == s.drive_plant.t_ns
        assert all("run" in vars(net) for net in s.cpu.program.networks)   # compiled before the first cycle
        s.step()
        first = s.cpu.last_cycle_ns
        s.run_for(0.3)
    finally:
        s.close()
    assert s.cpu.mode == "RUN" and first < MAX_CYCLE_NS, first
    assert not [d for d in s.cpu.diagnostics if d["kind"] == "time_error"]


def test_a_first_cycle_that_overruns_still_goes_to_stop(h, tags):
    """The cycle monitor is not blunted: a network that takes 350 ms in the first cycle (over 2 x 150 ms)."""
    s = h.session(tags, "demo", wiring=Wiring.PTY, timing=Timing(cycle_ms=10.0))
    try:
        s.start()
        net = s.cpu.program.networks[26]
        compiled = net.run

        def slow(ctx):
            compiled(ctx)
            time.sleep(0.35)

        net.run = slow
        s.run_program(timeout_s=5.0)
    finally:
        s.close()
    assert s.cpu.mode == "STOP" and s.cpu.scan_count == 1
    assert s.cpu.stop_reason == "maximum cycle time 150 ms exceeded twice in one cycle"
    assert s.ended_by == "cpu_stop"


def _start_once(folder: Path, state: Path) -> dict:
    """`camdrum run --realtime` with both doors on free loopback ports, for 1 s of PLC time: its summary,
    and the first cycle's time and any time error from its trace."""
    folder.mkdir()
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.run([sys.executable, "-m", "camdrum.cli", "run", "--realtime", "--plant", "standin",
                           "--s7", "127.0.0.1:0", "--opcua", "127.0.0.1:0", "--comm-state", str(state),
                           "--timeout", "1", "-q", "--trace", "t.jsonl", "--json", "s.json"],
                          cwd=folder, env=env, capture_output=True, text=True, timeout=300)
    assert (folder / "s.json").exists(), f"start in {folder.name} wrote no summary (exit {proc.returncode}): {proc.stderr}"
    summary = json.loads((folder / "s.json").read_text())
    scans = [r for r in map(json.loads, (folder / "t.jsonl").read_text().splitlines()) if r.get("kind") == "scan"]
    return {"exit": proc.returncode, "stderr": proc.stderr, "cpu": summary["cpu"], "ended_by": summary["ended_by"],
            "scans": len(scans), "first_cycle_ns": scans[0]["cycle_ns"] if scans else None,
            "time_errors": sum(1 for r in scans if r.get("events"))}


@pytest.mark.subprocess
@pytest.mark.slow
@pytest.mark.timeout(900)
def test_twenty_real_time_starts_with_every_door_open_all_go_to_run(tmp_path):
    """Issue 23: `camdrum run --realtime --opcua ...` went to STOP on its first scan in 5 of 5 runs. Twenty
    starts with the S7 and the OPC UA door open, two at a time (each door process takes seconds of CPU to
    come up, most of it the OPC UA server's address space): every CPU stays in RUN, the first cycle under
    the maximum cycle time, and no cycle overruns."""
    state = tmp_path / "comm"                       # one certificate for all: made by the first start
    runs = [_start_once(tmp_path / "0", state)]
    with ThreadPoolExecutor(max_workers=2) as pool:
        runs += list(pool.map(lambda i: _start_once(tmp_path / str(i), state), range(1, 20)))
    bad = [(i, r) for i, r in enumerate(runs)
           if r["cpu"]["mode"] != "RUN" or r["ended_by"] != "timeout" or r["time_errors"]
           or r["first_cycle_ns"] is None or r["first_cycle_ns"] >= MAX_CYCLE_NS]
    assert not bad, bad
    assert all(r["exit"] == 1 and r["scans"] > 10 for r in runs)     # exit 1: not completed, by --timeout
