"""The opt-in engine on pymodbus's own server and datastore, over a pty cable (8N1)."""
from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import threading
import time
import tty

import pytest
from pymodbus.client import ModbusSerialClient
from pymodbus.exceptions import ModbusIOException

from pathlib import Path

from drive_sim import rtu
from plc import rtu_line
from drive_sim.coupling import DrivePlant
from drive_sim.drive import Drive
from drive_sim.inertial_load import InertialLoad
from drive_sim.pymodbus_engine import PtyCable, PymodbusDrive, serve

pytestmark = pytest.mark.serial
REPO = Path(__file__).resolve().parents[2]

LINE = rtu_line.LineFormat(9600, "N", 1)


def _start(drive: Drive):
    model = DrivePlant(drive, InertialLoad(t0_ns=drive.t_ns))
    engine = PymodbusDrive(drive, model, slave_id=1, tick_ns=5_000_000)
    cable = PtyCable.open()
    stop, ready = threading.Event(), threading.Event()
    thread = threading.Thread(target=serve, args=(engine, cable.drive_path, LINE, stop, lambda _: ready.set(), cable),
                              daemon=True)
    thread.start()
    assert ready.wait(5), "pymodbus server did not start"
    return engine, cable, stop, thread


@pytest.fixture
def served(nfo):
    """(engine, master's path) for a drive in bus mode, watchdog off."""
    engine, cable, stop, thread = _start(Drive(nfo, watchdog_ms=0, initial_mode="bus", t0_ns=time.monotonic_ns()))
    yield engine, cable.master_path
    stop.set()
    thread.join(timeout=3)
    cable.close()


@pytest.fixture
def client(served):
    engine, path = served
    c = ModbusSerialClient(path, baudrate=9600, parity="N", stopbits=1, bytesize=8, timeout=0.3, retries=0)
    assert c.connect()
    yield c, engine
    c.close()


def _until(cond, timeout_s=2.0):
    end = time.monotonic() + timeout_s
    while not cond() and time.monotonic() < end:
        time.sleep(0.01)
    return cond()


def test_setpoint_and_run_through_pymodbus_then_the_actual_frequency_rises(client, nfo, reg):
    c, engine = client
    drive = engine.drive
    assert not c.write_register(reg("accel_s"), 5, device_id=1).isError()  # 0.5 s per 50 Hz (s x10)
    assert not c.write_register(reg("setpoint_hz"), 305, device_id=1).isError()
    assert drive.setpoint_hz == pytest.approx(30.5)
    assert c.read_holding_registers(reg("setpoint_hz"), count=1, device_id=1).registers == [305]
    assert not c.write_registers(reg("command"), [nfo.command.run_input], device_id=1).isError()
    assert drive.running
    # the model advances in real time while pymodbus serves: the ramp reaches the setpoint
    assert _until(lambda: c.read_input_registers(reg("output_hz"), count=1, device_id=1).registers == [305])
    assert drive.output_hz == pytest.approx(30.5)
    assert engine.ticker.model.state.drum_hz > 0  # and the load behind it turns


def test_adi_access_violations_get_exception_02(client, reg):
    c, engine = client
    r = c.read_holding_registers(reg("output_hz") + 1, count=1, device_id=1)   # not an ADI's base register
    assert r.isError() and r.exception_code == 2
    r = c.read_holding_registers(reg("output_hz"), count=2, device_id=1)       # beyond the ADI's one register
    assert r.isError() and r.exception_code == 2
    r = c.write_register(reg("output_hz"), 100, device_id=1)                   # read-only ADI
    assert r.isError() and r.exception_code == 2
    assert engine.drive.output_hz == 0.0 and engine.stats["exception_02"] == 3


def test_exception_02_on_the_wire(served, reg):
    engine, path = served
    fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
    tty.setraw(fd)
    try:
        os.write(fd, rtu.read_request(1, reg("output_hz") + 1, 1))
        got = _read(fd, 5)
    finally:
        os.close(fd)
    assert got == rtu_line.with_crc(bytes([1, 0x83, 0x02]))


def test_the_profiles_refusal_codes_come_through(served, nfo, reg):
    engine, path = served
    drive = engine.drive
    c = ModbusSerialClient(path, baudrate=9600, timeout=0.3, retries=0)
    assert c.connect()
    try:
        drive.fault_code = nfo.fault_codes.comm_loss
        r = c.write_register(reg("command"), nfo.command.run_input, device_id=1)
        assert r.isError() and r.exception_code == nfo.exceptions.faulted and not drive.running
        r = c.write_register(reg("setpoint_hz"), 9999, device_id=1)
        assert r.isError() and r.exception_code == nfo.exceptions.out_of_range
        assert not c.write_register(reg("mode"), nfo.modes.local, device_id=1).isError()
        r = c.write_register(reg("setpoint_hz"), 100, device_id=1)
        assert r.isError() and r.exception_code == nfo.exceptions.not_in_bus_mode and drive.setpoint_hz == 0.0
    finally:
        c.close()


def test_the_verbose_log_shows_the_frames_as_they_were_on_the_wire(client, reg, caplog):
    """The log's frames come from pymodbus's public hooks and our codec, not from pymodbus's internal encode()."""
    import logging

    c, engine = client
    engine.verbose = True
    caplog.set_level(logging.INFO, logger="drive_sim.pymodbus_engine")
    assert not c.read_holding_registers(reg("output_hz"), count=1, device_id=1).isError()
    assert not c.write_register(reg("setpoint_hz"), 250, device_id=1).isError()
    assert not c.write_registers(reg("preset_1"), [1610], device_id=1).isError()
    assert c.read_holding_registers(reg("output_hz") + 1, count=1, device_id=1).isError()
    assert _until(lambda: sum(r.message.startswith("tx") for r in caplog.records) == 4)
    lines = [r.getMessage() for r in caplog.records]
    sent = [rtu.read_request(1, reg("output_hz"), 1), rtu.write_single_request(1, reg("setpoint_hz"), 250),
            rtu.write_multiple_request(1, reg("preset_1"), [1610]), rtu.read_request(1, reg("output_hz") + 1, 1)]
    assert [line.split("  ")[0] for line in lines if line.startswith("rx")] == [f"rx {f.hex(' ')}" for f in sent]
    tx = [bytes.fromhex(line.split("  ")[0][3:]) for line in lines if line.startswith("tx")]
    assert all(rtu_line.crc_ok(f) for f in tx) and tx[1] == sent[1] and tx[2] == rtu_line.with_crc(sent[2][:6])
    assert tx[3] == rtu_line.with_crc(bytes([1, 0x83, 2])) and "exception 02" in lines[-1]


def test_other_id_gets_no_answer(client, reg):
    c, engine = client
    with pytest.raises(ModbusIOException, match="No response"):
        c.read_holding_registers(reg("output_hz"), count=1, device_id=7)
    assert engine.stats["other_id"] == 1 and engine.stats["replies"] == 0
    assert c.read_holding_registers(reg("output_hz"), count=1, device_id=1).registers == [0]  # line still in step


def test_broadcast_write_is_applied_and_not_answered(served, reg):
    engine, path = served
    fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
    tty.setraw(fd)
    try:
        os.write(fd, rtu_line.with_crc(bytes([0, 6]) + reg("setpoint_hz").to_bytes(2, "big") + (123).to_bytes(2, "big")))
        assert _until(lambda: engine.drive.setpoint_hz == pytest.approx(12.3))
        assert _read(fd, 1, timeout_s=0.3) == b""
    finally:
        os.close(fd)
    assert engine.stats["broadcast"] == 1 and engine.stats["replies"] == 0


def test_requests_feed_the_watchdog(nfo, reg):
    drive = Drive(nfo, watchdog_ms=300, initial_mode="bus", t0_ns=time.monotonic_ns())
    engine, cable, stop, thread = _start(drive)
    c = ModbusSerialClient(cable.master_path, baudrate=9600, timeout=0.3, retries=0)
    try:
        assert c.connect()
        assert not c.write_register(reg("setpoint_hz"), 100, device_id=1).isError()
        assert not c.write_register(reg("command"), nfo.command.run_input, device_id=1).isError()
        for _ in range(8):  # 0.8 s of polling every 0.1 s: longer than the watchdog, never tripped
            assert not c.read_holding_registers(reg("fault_code"), count=1, device_id=1).isError()
            time.sleep(0.1)
        assert drive.running and drive.fault_code == 0
        assert _until(lambda: drive.fault_code == nfo.fault_codes.comm_loss)  # silence trips it
        assert not drive.running
    finally:
        c.close()
        stop.set()
        thread.join(timeout=3)
        cable.close()


def test_camdrum_drive_engine_pymodbus_on_a_pty(reg, io):
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-m", "camdrum.cli", "drive", "--engine", "pymodbus", "--pty",
                             "--initial-mode", "bus"], cwd=REPO, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        path = io.first_line(proc)
        assert path.startswith("/dev/"), proc.stderr.read() if proc.poll() is not None else path
        c = ModbusSerialClient(path, baudrate=9600, timeout=0.5, retries=0)
        assert c.connect()
        assert not c.write_register(reg("setpoint_hz"), 161, device_id=1).isError()
        assert c.read_holding_registers(reg("setpoint_hz"), count=1, device_id=1).registers == [161]
        c.close()
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err
    report = json.loads(err.strip().splitlines()[-1])
    assert report["engine"] == "pymodbus" and report["stats"]["requests"] == 2


def test_paced_only_options_are_refused_with_the_pymodbus_engine():
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    done = subprocess.run([sys.executable, "-m", "camdrum.cli", "drive", "--engine", "pymodbus", "--pty",
                           "--turnaround-ms", "5"], cwd=REPO, env=env, capture_output=True, text=True, timeout=20)
    assert done.returncode == 2 and "--turnaround-ms" in done.stderr
    done = subprocess.run([sys.executable, "-m", "camdrum.cli", "drive", "--engine", "pymodbus", "--pty",
                           "--framing", "strict"], cwd=REPO, env=env, capture_output=True, text=True, timeout=20)
    assert done.returncode == 2 and "--framing strict" in done.stderr


def _read(fd, n, timeout_s=1.0):
    got, end = b"", time.monotonic() + timeout_s
    while len(got) < n and time.monotonic() < end:
        if select.select([fd], [], [], 0.05)[0]:
            got += os.read(fd, 256)
    return got
