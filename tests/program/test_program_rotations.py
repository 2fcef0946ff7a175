"""Rotation sources for HSC1 (`--rotations`), against independent Modbus I/O modules.

The I/O module is modbus-tk (not pymodbus, which our source uses as the client), serving
a counter register over TCP on loopback, or a digital input over RTU on a pty. An
encoder thread turns the emulated drive's output frequency into drum revolutions
(16.1 Hz of drive frequency per drum Hz), as the drum's pulse sensor would, and
puts them on the module. The soft-PLC runs against that drive through `--port`.
"""
from __future__ import annotations

import json
import os
import select
import socket
import threading
import time
from contextlib import contextmanager

import pytest

from drive_sim.drive import Drive
from drive_sim.faults import Faults
from rig.profile import load_profile
from drive_sim.pty import open_pty_pair
from drive_sim.server import RtuServer
from drive_sim.slave import RtuSlave
from job.run_cli import format_summary, main
from job.session import DriveOptions, Wiring, build_session
from job.rotation_source import ModbusPoint, RotationSourceError, parse_modbus

SUPPLY_HZ_PER_DRUM_HZ = 16.1  # eq. 1.26
pytestmark = pytest.mark.filterwarnings("ignore:isSet:DeprecationWarning")  # modbus-tk's own


class Encoder(threading.Thread):
    """The drum's once-per-revolution sensor on the emulated drive, written to a Modbus I/O module."""

    def __init__(self, drive: Drive, lock: threading.Lock, write) -> None:
        super().__init__(daemon=True, name="encoder")
        self.drive, self.lock, self.write = drive, lock, write
        self.revolutions = 0.0
        self.stop = threading.Event()

    def run(self) -> None:
        t = time.monotonic()
        while not self.stop.wait(0.005):
            now = time.monotonic()
            with self.lock:
                self.drive.advance(time.monotonic_ns(), 0.0)
                hz = self.drive.output_hz
            self.revolutions += abs(hz) / SUPPLY_HZ_PER_DRUM_HZ * (now - t)
            t = now
            self.write(self.revolutions)


class LockedSlave:
    def __init__(self, slave: RtuSlave, lock: threading.Lock) -> None:
        self.slave, self.lock, self.profile = slave, lock, slave.profile

    def handle_frame(self, frame: bytes, now_ns: int):
        with self.lock:
            self.slave.drive.advance(max(now_ns, self.slave.drive.t_ns), 0.0)
            return self.slave.handle_frame(frame, now_ns)


@contextmanager
def drive_on_a_pty():
    """The emulated NFO drive served on a pty, as a real drive on a serial port: (path, drive, lock)."""
    lock = threading.Lock()
    drive = Drive(load_profile("nfo-sinus"), t0_ns=time.monotonic_ns())
    pair = open_pty_pair()
    stop = threading.Event()
    server = RtuServer(pair.fd, LockedSlave(RtuSlave(drive, 1, Faults()), lock))
    thread = threading.Thread(target=server.serve, args=(stop,), daemon=True)
    thread.start()
    try:
        yield pair.path, drive, lock
    finally:
        stop.set()
        thread.join(timeout=2)
        pair.close()


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@contextmanager
def pty_bridge():
    """Two pty pairs joined back to back: a serial line with a device path at each end."""
    a, b = open_pty_pair(), open_pty_pair()
    stop = threading.Event()

    def relay():
        while not stop.is_set():
            ready, _, _ = select.select([a.fd, b.fd], [], [], 0.05)
            for src, dst in ((a.fd, b.fd), (b.fd, a.fd)):
                if src in ready:
                    try:
                        os.write(dst, os.read(src, 256))
                    except BlockingIOError:
                        pass

    thread = threading.Thread(target=relay, daemon=True)
    thread.start()
    try:
        yield a.path, b.path
    finally:
        stop.set()
        thread.join(timeout=2)
        a.close()
        b.close()


def run_until_complete(session, limit_s: float) -> None:
    session.start()
    end = time.monotonic() + limit_s
    while time.monotonic() < end and not (session.completed and not session.cpu.read("Program_Active")):
        session.step()


@pytest.mark.parametrize("text,point", [
    ("modbus:tcp://127.0.0.1:5020:1:30001", ModbusPoint("tcp://127.0.0.1:5020", 1, 30001)),
    ("modbus:/dev/ttyUSB1:7:10003", ModbusPoint("/dev/ttyUSB1", 7, 10003)),
    ("modbus:/dev/ttyUSB1@19200:247:40010/32", ModbusPoint("/dev/ttyUSB1", 247, 40010, 2, 19200)),
])
def test_modbus_specs(text, point):
    assert parse_modbus(text) == point
    assert point.address == point.register % 10000 - 1


@pytest.mark.parametrize("text,says", [
    ("modbus:30001", "expected modbus:DEVICE:ID:REGISTER"),
    ("modbus:/dev/x:0:30001", "unit id '0' is not 1..247"),
    ("modbus:/dev/x:1:20001", "is not 10001.. (input)"),
    ("modbus:/dev/x:1:30000", "is not 10001.. (input)"),
    ("modbus:/dev/x:1:10001/32", "'/32' is for counter registers"),
    ("modbus:/dev/x@fast:1:30001", "baud rate 'fast'"),
    ("modbus:tcp://host:1:30001", "expected tcp://host:port, got 'tcp://host'"),
    ("modbus:tcp://host:x:1:30001", "expected tcp://host:port"),
])
def test_bad_modbus_specs(text, says):
    with pytest.raises(RotationSourceError) as e:
        parse_modbus(text)
    assert says in str(e.value)


def test_bad_or_unreachable_sources_exit_2_with_a_message(capsys):
    dead = f"modbus:tcp://127.0.0.1:{free_port()}:1:30001"
    for spec, says in (("sometimes", "expected plant | estimate"), ("modbus:/dev/x:1:2", "is not 10001.."),
                       (dead, "no reading from the input register 30001 of unit 1 on tcp://127.0.0.1")):
        assert main(["-q", "--no-trace", "--plant", "standin", "--rotations", spec]) == 2
        err = capsys.readouterr().err
        assert says in err and "Traceback" not in err, err


def test_estimate_integrates_the_read_back_frequency_and_says_it_is_an_estimate(tmp_path):
    out = tmp_path / "s.json"
    code = main(["-q", "--no-trace", "--plant", "standin", "--rotations", "estimate", "--json", str(out)])
    summary = json.loads(out.read_text())
    assert code == 0 and summary["completed"]
    src = summary["rotation_source"]
    assert src["kind"] == "estimate" and src["estimate"] is True and "ESTIMATE" in src["label"]
    # The drum really turned as much (the plant counts it): the estimate is within a revolution or two.
    assert summary["plant"]["drum_revolutions"] == pytest.approx(src["drum_revolutions"], abs=2.0)
    assert "ESTIMATE" in format_summary(summary).splitlines()[1]


@pytest.mark.realtime
@pytest.mark.serial
def test_port_counts_from_a_counter_register_of_a_tcp_io_module(tags):
    """Issue 11 item 3: `--port` with `--rotations modbus:tcp://...`; the program completes on the module's count."""
    pytest.importorskip("modbus_tk", reason="modbus-tk is the independent I/O module")
    from modbus_tk import defines, modbus_tcp

    port = free_port()
    module = modbus_tcp.TcpServer(port=port, address="127.0.0.1")
    module.start()
    unit = module.add_slave(3)
    unit.add_block("counter", defines.ANALOG_INPUTS, 4, 2)
    unit.set_values("counter", 4, [0xFFFF, 0xFFFA])  # a 32-bit counter about to roll over
    try:
        with drive_on_a_pty() as (path, drive, lock):
            start = 0xFFFF_FFFA
            encoder = Encoder(drive, lock, lambda rev: unit.set_values(
                "counter", 4, [(start + int(rev)) >> 16 & 0xFFFF, (start + int(rev)) & 0xFFFF]))
            encoder.start()
            s = build_session(_program(), wiring=Wiring.PORT, drive=DriveOptions(device=path, emulated=True), actions=None, tags=tags,
                              rotations=f"modbus:tcp://127.0.0.1:{port}:3:30005/32")
            try:
                run_until_complete(s, 30)
            finally:
                encoder.stop.set()
                s.close()
    finally:
        module.stop()
    summary = s.summary()
    assert summary["completed"] and summary["rotations"] >= 3, summary
    assert abs(summary["rotations"] - int(encoder.revolutions)) <= 1
    assert summary["rotation_source"]["kind"] == "modbus" and summary["rotation_source"]["polls"] > 20
    assert summary["stops"][0]["reason"] == "count limit"


@pytest.mark.realtime
@pytest.mark.serial
def test_port_counts_the_pulses_on_a_digital_input_of_an_rtu_io_module(tags, caplog):
    """The same over RTU on a second serial line: the pulse on a digital input, one rising edge per revolution."""
    pytest.importorskip("modbus_tk", reason="modbus-tk is the independent I/O module")
    import serial
    from modbus_tk import defines, modbus_rtu

    caplog.set_level("CRITICAL", logger="modbus_tk")  # its server thread complains of the closed pty on stop

    with pty_bridge() as (module_end, plc_end), drive_on_a_pty() as (path, drive, lock):
        module = modbus_rtu.RtuServer(serial.Serial(module_end, baudrate=9600))
        module.start()
        unit = module.add_slave(2)
        unit.add_block("inputs", defines.DISCRETE_INPUTS, 0, 8)
        # High for the first half of each revolution.
        encoder = Encoder(drive, lock, lambda rev: unit.set_values("inputs", 5, [int(rev % 1.0 < 0.5)]))
        encoder.start()
        s = build_session(_program(), wiring=Wiring.PORT, drive=DriveOptions(device=path, emulated=True), actions=None, tags=tags,
                          rotations=f"modbus:{plc_end}:2:10006")
        try:
            run_until_complete(s, 30)
        finally:
            encoder.stop.set()
            s.close()
            module.stop()
    summary = s.summary()
    assert summary["completed"] and 3 <= summary["rotations"] <= int(encoder.revolutions) + 1, summary
    assert summary["rotation_source"]["errors"] == 0


@pytest.mark.realtime
@pytest.mark.serial
def test_port_without_a_source_warns_at_start_and_says_so_in_the_json(tmp_path, capsys):
    out = tmp_path / "s.json"
    with drive_on_a_pty() as (path, drive, lock):
        code = main(["--no-trace", "--port", path, "--emulated-drive", "--timeout", "1", "--json", str(out), "--at", "t=0.1s:press Init"])
    err = capsys.readouterr().err
    assert code == 1
    assert "warning: no rotation source" in err and "rotations: none: nothing counts rotations" in err
    assert json.loads(out.read_text())["rotation_source"]["kind"] == "none"


def _program():
    from networks.program_file import TestProgram

    return TestProgram(name="three", steps=[{"speed_kmh": 12, "rotations": 3}])  # 1 rev/s, a short ramp


def test_a_counter_that_jumps_back_is_a_restarted_module_not_65000_revolutions(monkeypatch):
    from job.rotation_source import ModbusRotations

    src = ModbusRotations(parse_modbus("modbus:tcp://127.0.0.1:1:1:30001"))
    readings = iter([65530, 65534, 3, 5, 1, 2])  # rolls over (+5), then the module restarts at 1
    monkeypatch.setattr(src, "_read", lambda: next(readings))
    clock = iter([0.0, 1.0, 2.0, 3.0, 3.05, 4.0])
    monkeypatch.setattr("job.rotation_source.time.monotonic", lambda: next(clock))
    for _ in range(6):
        src._poll_once()
    assert src.revolutions(0) == 4 + 5 + 2 + 1 and src.status()["counter_resets"] == 1
    src.close()


@pytest.mark.subprocess
def test_an_unreachable_module_is_told_in_our_words_only_however_the_source_is_imported():
    """pymodbus's own "Connection to (…) failed" stays off stderr, even without the drive's link loaded."""
    import subprocess
    import sys

    code = ("from job.rotation_source import RotationSourceError, make_source\n"
            f"try: make_source('modbus:tcp://127.0.0.1:{free_port()}:1:30001', emulated=False, read_hz=float)\n"
            "except RotationSourceError as e: print(e)\n")
    repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=repo,
                          env={**os.environ, "PYTHONPATH": repo})
    assert "no reading from the input register 30001" in done.stdout, done.stderr
    assert done.stderr == ""
