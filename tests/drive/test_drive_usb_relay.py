"""`camdrum drive --pty` behind a chunking relay, as behind a USB serial adapter (issue 23, item 1).

`drive_sim.usb_relay.ChunkingRelay` forwards both directions in random chunks of 1-8
bytes with 1-16 ms pauses (seeded): gaps inside a frame far longer than t1.5 and t3.5.
With length framing (the default) mbpoll, minimalmodbus and `camdrum run --port` get
every reply; with strict framing the same relay costs most of them.
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from drive_sim.usb_relay import ChunkingRelay

pytestmark = [pytest.mark.serial, pytest.mark.subprocess]
REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def relayed(drive_process):
    """`relayed(*args, seed=0)`: `camdrum drive --pty ARGS` behind a ChunkingRelay; (relay, drive process)."""
    relays: list[ChunkingRelay] = []

    def start(*args: str, seed: int = 0) -> tuple[ChunkingRelay, subprocess.Popen]:
        proc, path = drive_process("--pty", "--watchdog-ms", "0", *args)
        assert path.startswith("/dev/"), path
        relays.append(ChunkingRelay(path, seed=seed))
        return relays[-1], proc

    yield start
    for relay in relays:
        relay.close()


def report_of(proc: subprocess.Popen) -> tuple[dict, str]:
    """Ctrl-C; (the exit report, the first line on stderr)."""
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err
    lines = err.strip().splitlines()
    return json.loads(lines[-1]), lines[0]


def clean(stats: dict) -> bool:
    """Nothing the line dropped or split."""
    return not any(stats.get(k) for k in ("too_short", "bad_crc", "line_voided_partial", "line_voided_t15"))


@pytest.mark.skipif(shutil.which("mbpoll") is None, reason="mbpoll not installed (apt-get install mbpoll; .ci/run does)")
def test_mbpoll_gets_every_reply_through_the_relay(relayed, reg):
    relay, proc = relayed(seed=1)

    def mbpoll(ref: int, *values: str) -> subprocess.CompletedProcess:
        return subprocess.run(["mbpoll", "-m", "rtu", "-a", "1", "-b", "9600", "-P", "none", "-t", "4",
                               "-r", str(ref + 1), "-1", "-o", "1", relay.path, *values],
                              capture_output=True, text=True, timeout=20)

    try:
        runs = [mbpoll(reg("mode"), "3"), mbpoll(reg("setpoint_hz"), "161")]
        runs += [mbpoll(reg(role)) for role in ("setpoint_hz", "output_hz", "mode") for _ in range(4)]
    finally:
        report, first = report_of(proc)
    assert [r.returncode for r in runs] == [0] * 14, [r.stdout + r.stderr for r in runs if r.returncode]
    assert f"[{reg('setpoint_hz') + 1}]: \t161" in runs[2].stdout
    assert first.startswith("camdrum drive: framing length")
    assert report["framing"] == {"mode": "length", "frame_timeout_ms": 50.0}
    stats = report["stats"]
    assert stats["requests"] == stats["replies"] == 14 and clean(stats), stats
    assert relay.chunks["requests"] > 14 and relay.chunks["replies"] > 14   # both directions came in pieces


def test_minimalmodbus_drives_the_drive_through_the_relay(relayed, reg, nfo):
    minimalmodbus = pytest.importorskip("minimalmodbus", reason="minimalmodbus not installed (pip install '.[test]')")
    relay, proc = relayed(seed=2)
    inst = minimalmodbus.Instrument(relay.path, 1)
    inst.serial.baudrate, inst.serial.timeout = 9600, 1.0
    try:
        inst.write_register(reg("mode"), nfo.modes.bus, functioncode=6)
        inst.write_register(reg("setpoint_hz"), 16.1, number_of_decimals=1, functioncode=6)
        inst.write_registers(reg("preset_1"), [1610])                             # FC16: 9 + 2 bytes
        assert inst.read_register(reg("preset_1"), 2) == pytest.approx(16.1)
        assert inst.read_register(reg("setpoint_hz"), 1) == pytest.approx(16.1)
        assert inst.read_long(reg("current_a"), signed=True) >= 0                 # a 9-byte reply, chunked
        with pytest.raises(minimalmodbus.IllegalRequestError):                    # an exception reply, chunked
            inst.read_register(reg("output_hz") + 1)
        for _ in range(8):
            assert inst.read_register(reg("mode")) == nfo.modes.bus
    finally:
        inst.serial.close()
        report, _ = report_of(proc)
    stats = report["stats"]
    assert stats["requests"] == stats["replies"] == 15 and stats["exception_02"] == 1 and clean(stats), stats


def test_strict_framing_loses_most_requests_through_the_same_relay(relayed, reg):
    """The contrast: t3.5 splits the chunked requests, so most get no reply (counted as too short, bad CRC)."""
    minimalmodbus = pytest.importorskip("minimalmodbus", reason="minimalmodbus not installed (pip install '.[test]')")
    relay, proc = relayed("--framing", "strict", seed=2)
    inst = minimalmodbus.Instrument(relay.path, 1)
    inst.serial.baudrate, inst.serial.timeout = 9600, 0.3
    good = 0
    try:
        for _ in range(10):
            try:
                inst.read_register(reg("mode"))
                good += 1
            except (minimalmodbus.NoResponseError, minimalmodbus.InvalidResponseError):
                pass
    finally:
        inst.serial.close()
        report, first = report_of(proc)
    assert first.startswith("camdrum drive: framing strict") and report["framing"]["mode"] == "strict"
    stats = report["stats"]
    assert good <= 5 and stats.get("replies", 0) == good, (good, stats)
    assert stats.get("too_short", 0) + stats.get("bad_crc", 0) + stats.get("line_voided_t15", 0) >= 10 - good


def test_camdrum_run_port_completes_through_the_relay(relayed, tmp_path):
    """The soft-PLC as master, both directions chunked: the program completes and no transaction fails.

    Tried twice when the first run went to STOP on its first scans (maximum cycle time exceeded
    while starting on a loaded machine: issue 23, item 2, not the line); the drive serves both runs.
    """
    relay, proc = relayed(seed=3)
    prog, out = tmp_path / "two.yaml", tmp_path / "s.json"
    prog.write_text("name: two\nsteps:\n  - {speed_kmh: 12, rotations: 2}\n")
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    try:
        for _ in range(2):
            run = subprocess.run([sys.executable, "-m", "camdrum.cli", "run", str(prog), "--port", relay.path,
                                  "--emulated-drive", "--timeout", "15", "--rotations", "estimate", "--no-trace",
                                  "--json", str(out)], cwd=tmp_path, env=env, capture_output=True, text=True,
                                 timeout=60)
            if "maximum cycle time" not in run.stderr:
                break
    finally:
        report, _ = report_of(proc)
    assert run.returncode == 0, run.stderr
    summary = json.loads(out.read_text())
    assert summary["completed"] and summary["rotations"] >= 2, summary
    assert set(summary["modbus"]["by_status"]) == {"16#0000"}, summary["modbus"]   # not one retry exhausted
    stats = report["stats"]
    assert stats["replies"] == stats["requests"] >= summary["modbus"]["transactions"] and clean(stats), stats
