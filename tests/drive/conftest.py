"""Shared fixtures for the drive emulator's tests."""
from __future__ import annotations

import threading

import pytest

from drive_sim.drive import Drive
from drive_sim.profile import Role, load_profile
from drive_sim.pty import open_pty_pair
from drive_sim.rtu import LineFormat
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
    server = RtuServer(pair.fd, slave, LineFormat(9600, "N", 1), t15_slack_ns=0)  # the letter of the standard
    stop = threading.Event()
    thread = threading.Thread(target=server.serve, args=(stop,), daemon=True)
    thread.start()
    yield pair.path, slave, server
    stop.set()
    thread.join(timeout=2)
    pair.close()
