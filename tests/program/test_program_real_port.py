"""`camdrum run --port` against a drive in another process, as against the real one.

The emulated drive (`camdrum drive --pty`) stands in for the NFO Sinus on the far end
of a real serial path; the soft-PLC opens that path as it would open /dev/ttyUSB0.
With no plant behind a real drive the revolutions come from `--rotations`: here the
estimate from the drive's read-back output frequency, so the program completes.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.subprocess
def test_camdrum_run_port_drives_a_separate_drive_process(tmp_path, io):
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    drive = subprocess.Popen([sys.executable, "-m", "camdrum.cli", "drive", "--pty"], cwd=tmp_path, env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        port = io.first_line(drive)
        assert port.startswith("/dev/"), port
        out = tmp_path / "s.json"
        prog = tmp_path / "two.yaml"
        prog.write_text("name: two\nsteps:\n  - {speed_kmh: 12, rotations: 2}\n")
        run = subprocess.run([sys.executable, "-m", "camdrum.cli", "run", str(prog), "--port", port, "--emulated-drive", "--timeout", "8",
                              "--rotations", "estimate", "--no-trace", "--json", str(out)],
                             cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
    finally:
        drive.send_signal(signal.SIGINT)
        _, drive_err = drive.communicate(timeout=10)
    assert run.returncode == 0, run.stderr
    assert "rotations: ESTIMATE" in run.stderr and "(ESTIMATE" in run.stdout
    summary = json.loads(out.read_text())
    assert summary["completed"] and summary["rotations"] >= 2 and summary["rotation_source"]["estimate"]
    modbus = summary["modbus"]
    assert modbus["by_status"].get("16#0000", 0) > 50
    assert set(modbus["by_status"]) == {"16#0000"}  # every transaction answered and valid
    # Initialise, select, start: the drive ramped to preset 1 and the PLC read it back.
    assert abs(summary["steps"][0]["speed_kmh_reached"] - 12.0) < 0.05
    stats = json.loads(drive_err.strip().splitlines()[-1])["stats"]
    assert stats["replies"] == stats["requests"] >= modbus["transactions"]
