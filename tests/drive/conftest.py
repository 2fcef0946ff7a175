"""Shared fixtures for the drive emulator's tests."""
from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from drive_sim.drive import Drive
from rig.profile import Role, load_profile
from drive_sim.pty import open_pty_pair
from plc.rtu_line import LineFormat
from drive_sim.server import RtuServer
from drive_sim.slave import RtuSlave


@pytest.fixture(scope="session")
def nfo():
    return load_profile("nfo-sinus")


@pytest.fixture(scope="session")
def abb():
    return load_profile("abb-style")


@pytest.fixture
def reg(nfo):
    """PDU address of the nfo-sinus field with a role."""
    return lambda role: nfo.base_address(nfo.field(Role(role)))


@pytest.fixture
def bus_drive(nfo):
    return Drive(nfo, watchdog_ms=1000, initial_mode="bus")


@pytest.fixture
def slave(bus_drive):
    return RtuSlave(bus_drive, slave_id=1)


@pytest.fixture
def pty_server(nfo):
    """An RtuServer on a pty pair in a thread; yields (path, slave, server)."""
    pair = open_pty_pair()
    drive = Drive(nfo, watchdog_ms=0, initial_mode="bus")
    slave = RtuSlave(drive, slave_id=1)
    server = RtuServer(pair.fd, slave, LineFormat(9600, "N", 1), framing="strict", t15_slack_ns=0)  # the letter of the standard
    stop = threading.Event()
    thread = threading.Thread(target=server.serve, args=(stop,), daemon=True)
    thread.start()
    yield pair.path, slave, server
    stop.set()
    thread.join(timeout=2)
    pair.close()


@pytest.fixture
def drive_process(io):
    """`drive_process(*args)` starts `camdrum drive ARGS`: (process, its first line), read with a timeout.

    A process still running at the end of the test is killed.
    """
    repo = Path(__file__).resolve().parents[2]
    procs: list[subprocess.Popen] = []

    def start(*args: str) -> tuple[subprocess.Popen, str]:
        env = dict(os.environ, PYTHONPATH=str(repo) + os.pathsep + os.environ.get("PYTHONPATH", ""))
        proc = subprocess.Popen([sys.executable, "-m", "camdrum.cli", "drive", *args], cwd=repo, env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        procs.append(proc)
        first = io.first_line(proc)
        if not first:
            proc.kill()
            pytest.fail(f"camdrum drive printed nothing: {proc.communicate(timeout=10)[1]}")
        return proc, first

    yield start
    for proc in procs:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=10)
