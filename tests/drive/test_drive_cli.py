"""`camdrum drive` as a process: the pty path on the first line, mbpoll as an independent master, TCP."""
from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from pymodbus.client import ModbusTcpClient
from pymodbus import FramerType

from drive_sim import rtu
from plc import rtu_line
from rig.profile import Role, load_profile

pytestmark = pytest.mark.serial
REPO = Path(__file__).resolve().parents[2]
NFO = load_profile("nfo-sinus")


def reg(role: str) -> int:
    return NFO.base_address(NFO.field(Role(role)))


def stop(proc: subprocess.Popen, interrupt: bool = True) -> tuple[dict, str]:
    """Ctrl-C (or, `interrupt=False`, wait for it to end by itself); the exit report."""
    if interrupt:
        proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err
    return json.loads(err.strip().splitlines()[-1]), err


def test_pty_path_first_then_verbose_log_and_stats(drive_process, io):
    proc, path = drive_process("--pty", "-v", "--initial-mode", "bus")
    try:
        assert path.startswith("/dev/") and os.path.exists(path)
        fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
        import tty
        tty.setraw(fd)
        os.write(fd, rtu.read_request(1, reg("output_hz"), 1))
        got = io.read_bytes(fd, 7, timeout_s=3)
        os.close(fd)
        assert got == rtu_line.with_crc(bytes([1, 3, 2, 0, 0]))
    finally:
        report, err = stop(proc)
    assert "FREQ_OUT" in err and "rx 01 03" in err and "tx 01 03 02 00 00" in err
    assert report["stats"]["requests"] == 1 and report["stats"]["replies"] == 1


def test_bad_profile_is_reported_with_file_and_line(tmp_path):
    bad = tmp_path / "drive.yaml"
    bad.write_text((REPO / "rig/profiles/nfo-sinus.yaml").read_text().replace("stride: 4", "stride: 99"))
    env = dict(os.environ, PYTHONPATH=str(REPO))
    r = subprocess.run([sys.executable, "-m", "camdrum.cli", "drive", "--pty", "--profile", str(bad)],
                       cwd=REPO, env=env, capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and f"{bad}:11: addressing.stride" in r.stderr


@pytest.mark.parametrize("args,says", [
    (["--listen", "nonsense"], "--listen: expected HOST:PORT"),
    (["--listen", "127.0.0.1:99999"], "--listen: expected HOST:PORT with a port 0..65535"),
    (["--port", "socket://localhost"], "--port socket://HOST:PORT: expected HOST:PORT"),
    (["--pty", "--watchdog-ms", "-1"], "watchdog_ms must be >= 0"),
    (["--pty", "--frame-timeout-ms", "-1"], "--frame-timeout-ms must be >= 0"),
    (["--pty", "--faults", "no/such/faults.yaml"], "no/such/faults.yaml: cannot read"),
    (["--port", "/dev/ttyNOPE9"], "cannot open /dev/ttyNOPE9"),
])
def test_bad_options_exit_2_naming_what_is_wrong(args, says, capsys, monkeypatch):
    """Every option a user can get wrong: one line naming it, exit 2, no traceback."""
    from drive_sim.cli import main

    monkeypatch.setattr(signal, "signal", lambda *_: None)  # keep pytest's own Ctrl-C
    assert main(args) == 2
    err = capsys.readouterr().err
    assert says in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


@pytest.mark.skipif(shutil.which("mbpoll") is None, reason="mbpoll not installed (apt-get install mbpoll; .ci/run does)")
def test_mbpoll_writes_the_setpoint_and_reads_the_actual_frequency(drive_process):
    proc, path = drive_process("--pty", "--watchdog-ms", "0")

    def mbpoll(ref: int, *values: str) -> str:
        # mbpoll numbers references from 1: PDU address a is reference a + 1 (-0 would switch that off)
        r = subprocess.run(["mbpoll", "-m", "rtu", "-a", "1", "-b", "9600", "-P", "none", "-t", "4",
                            "-r", str(ref + 1), "-1", "-o", "1", path, *values],
                           capture_output=True, text=True, timeout=20)
        assert r.returncode == 0, r.stdout + r.stderr
        return r.stdout

    try:
        mbpoll(reg("mode"), "3")                       # initialise: bus standby
        mbpoll(reg("accel_s"), "5")                    # 0.5 s per 50 Hz
        mbpoll(reg("setpoint_hz"), "161")              # 16.1 Hz = 1 Hz drum
        mbpoll(reg("command"), str(0x101))
        assert f"[{reg('setpoint_hz') + 1}]: \t161" in mbpoll(reg("setpoint_hz"))
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            out = mbpoll(reg("output_hz"))
            if f"[{reg('output_hz') + 1}]: \t161" in out:
                break
            time.sleep(0.2)
        else:
            pytest.fail(f"actual frequency never reached 16.1 Hz: {out}")
        refused = subprocess.run(["mbpoll", "-m", "rtu", "-a", "1", "-b", "9600", "-P", "none", "-t", "4",
                                  "-r", str(reg("output_hz") + 2), "-1", "-o", "1", path],
                                 capture_output=True, text=True, timeout=20)
        assert "Illegal data address" in refused.stdout + refused.stderr
    finally:
        report, _ = stop(proc)
    assert report["stats"]["exception_02"] == 1


def test_listen_mode_serves_raw_rtu_over_loopback_tcp(drive_process):
    proc, url = drive_process("--listen", "127.0.0.1:0", "--initial-mode", "bus")
    try:
        host, port = url.removeprefix("socket://").rsplit(":", 1)
        c = ModbusTcpClient(host, port=int(port), framer=FramerType.RTU, timeout=1, retries=0)
        assert c.connect()
        assert not c.write_register(reg("setpoint_hz"), 222, device_id=1).isError()
        assert c.read_holding_registers(reg("setpoint_hz"), count=1, device_id=1).registers == [222]
        c.close()
    finally:
        report, _ = stop(proc)
    assert report["stats"]["replies"] == 2


def test_port_socket_url_connects_out_and_injects_faults():
    with socket.create_server(("127.0.0.1", 0)) as listener:
        port = listener.getsockname()[1]
        env = dict(os.environ, PYTHONPATH=str(REPO))
        proc = subprocess.Popen([sys.executable, "-m", "camdrum.cli", "drive", "--port", f"socket://127.0.0.1:{port}",
                                 "--fault-wrong-id", "1.0"], cwd=REPO, env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        listener.settimeout(20)
        conn, _ = listener.accept()
        with conn:
            conn.settimeout(2)
            conn.sendall(rtu.read_request(1, reg("output_hz"), 1))
            got, end = b"", time.monotonic() + 10
            while len(got) < 7 and time.monotonic() < end:   # bounded: recv gives b"" for ever once the peer is gone
                chunk = conn.recv(64)
                if not chunk:
                    break
                got += chunk
            assert len(got) >= 7, f"the drive sent {got!r} and then nothing (exit {proc.poll()})"
            assert got[0] == 2 and rtu_line.crc_ok(got)      # the injected wrong id
        report, _ = stop(proc, interrupt=False)  # the peer hung up: the drive ends by itself
    assert report["faults"] == {"wrong_id": 1}


def test_fault_file_is_validated_with_file_line_and_field(tmp_path):
    from drive_sim.cli import _parser, fault_config
    from rig.yamlconfig import ConfigError

    good = tmp_path / "faults.yaml"
    good.write_text("no_reply: 0.1\nlate_ms: 800\nseed: 4\n")
    cfg = fault_config(_parser().parse_args(["--pty", "--faults", str(good), "--fault-crc-error", "0.2"]))
    assert (cfg.no_reply, cfg.crc_error, cfg.late_ms, cfg.seed) == (0.1, 0.2, 800, 4)
    bad = tmp_path / "bad.yaml"
    bad.write_text("no_reply: 0.1\ncrc_eror: 0.2\n")
    with pytest.raises(ConfigError) as info:
        fault_config(_parser().parse_args(["--pty", "--faults", str(bad)]))
    assert (info.value.file, info.value.line, info.value.field) == (str(bad), 2, "crc_eror")
    with pytest.raises(ValueError, match="more than 1"):
        fault_config(_parser().parse_args(["--pty", "--fault-no-reply", "0.7", "--fault-late-reply", "0.7"]))


def test_port_opens_a_serial_device_with_pyserial():
    """A pty's far end stands in for /dev/ttyUSB0 (8N1: ptys refuse even parity here)."""
    import select

    from drive_sim.pty import open_pty_pair

    pair = open_pty_pair()
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.Popen([sys.executable, "-m", "camdrum.cli", "drive", "--port", pair.path, "--baud", "9600",
                             "--parity", "N", "--id", "5", "--profile", "nfo-sinus"], cwd=REPO, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        got, end = b"", time.monotonic() + 20
        while len(got) < 7 and time.monotonic() < end:
            os.write(pair.fd, rtu.read_request(5, reg("output_hz"), 1))   # until the emulator has the port open
            t = time.monotonic() + 0.5
            while len(got) < 7 and time.monotonic() < t:
                if select.select([pair.fd], [], [], 0.05)[0]:
                    got += os.read(pair.fd, 64)
        assert got == rtu_line.with_crc(bytes([5, 3, 2, 0, 0]))
    finally:
        report, _ = stop(proc)
        pair.close()
    assert report["stats"]["replies"] >= 1
