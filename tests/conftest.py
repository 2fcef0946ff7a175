"""Fixtures for every test directory: reads that give up instead of blocking the suite forever."""
from __future__ import annotations

import os
import select
import subprocess
import time
from types import SimpleNamespace

import pytest


def first_line(proc: subprocess.Popen, timeout_s: float = 20.0) -> str:
    """The first line `proc` writes on stdout, '' if none within `timeout_s` (the rest of stdout is dropped)."""
    fd, buf, end = proc.stdout.fileno(), b"", time.monotonic() + timeout_s
    while b"\n" not in buf and (left := end - time.monotonic()) > 0:
        if select.select([fd], [], [], left)[0]:
            chunk = os.read(fd, 4096)
            if not chunk:
                break
            buf += chunk
    return buf.split(b"\n", 1)[0].decode(errors="replace").strip()


def read_bytes(fd: int, n: int, timeout_s: float = 2.0) -> bytes:
    """Up to `n` bytes from `fd`, whatever has come within `timeout_s`."""
    got, end = b"", time.monotonic() + timeout_s
    while len(got) < n and (left := end - time.monotonic()) > 0:
        if select.select([fd], [], [], left)[0]:
            try:
                chunk = os.read(fd, n - len(got))
            except BlockingIOError:
                continue
            if not chunk:
                break
            got += chunk
    return got


@pytest.fixture(scope="session")
def io():
    """`io.first_line(proc, timeout_s)` and `io.read_bytes(fd, n, timeout_s)`: every read has a timeout."""
    return SimpleNamespace(first_line=first_line, read_bytes=read_bytes)


SLOW_TIMEOUT_S = 300


def pytest_collection_modifyitems(config, items):
    """A test marked slow gets 300 s instead of the configured 120 s, unless it names its own timeout."""
    for item in items:
        if item.get_closest_marker("slow") and not item.get_closest_marker("timeout"):
            item.add_marker(pytest.mark.timeout(SLOW_TIMEOUT_S))


def pytest_terminal_summary(terminalreporter, config):
    """How long the README's and docs' commands took (tests/test_examples.py), the slowest first."""
    if not hasattr(config, "camdrum_example_timings"):
        return
    total, slowest = config.camdrum_example_timings
    terminalreporter.write_line(f"README and docs commands: {len(slowest)} run in {total:.0f} s; slowest:")
    for seconds, argv in slowest[:8]:
        terminalreporter.write_line(f"  {seconds:6.1f} s  {argv}")
