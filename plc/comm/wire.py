"""Wireshark as the judge of the doors' bytes: capture loopback traffic, let tshark decode it.

`capture(ports)` records the loopback traffic of those TCP ports with dumpcap while its
block runs; `judge(pcap, s7=[...], opcua=[...])` has tshark decode it (S7 ports as
ISO-on-TCP, OPC UA ports as OPC UA binary) and returns every frame the server sent,
with what Wireshark's dissectors say of it. A frame is a problem when the dissector
calls it malformed, or names anything in it unknown. Wireshark's dissectors were
written from real CPUs' traffic, by people who never saw this code.

Capturing needs root (or dumpcap's capabilities); `unavailable()` says why it cannot run.
"""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Frame:
    """One frame the server sent: number, protocol column, info column, expert messages."""

    number: int
    protocols: str
    info: str
    expert: str

    @property
    def problem(self) -> bool:
        text = f"{self.info} {self.expert}"
        return "Malformed" in text or "Unknown" in text or "malformed" in self.protocols


class CaptureError(RuntimeError):
    """dumpcap or tshark could not do its part."""


def unavailable() -> str | None:
    """Why capturing cannot run here (None if it can)."""
    for tool in ("dumpcap", "tshark"):
        if shutil.which(tool) is None:
            return f"{tool} is not installed (apt package tshark; .ci/run installs it)"
    if os.geteuid() != 0:
        return "capturing on loopback needs root (or dumpcap's capabilities)"
    return None


@contextmanager
def capture(ports: list[int], timeout_s: float = 10.0) -> Iterator[Path]:
    """Record the loopback traffic of TCP `ports` into a pcapng file while the block runs."""
    folder = Path(tempfile.mkdtemp(prefix="camdrum-wire-"))
    path = folder / "capture.pcapng"
    expression = " or ".join(f"tcp port {p}" for p in ports)
    proc = subprocess.Popen(["dumpcap", "-q", "-i", "lo", "-f", expression, "-w", str(path)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + timeout_s
    while not (path.exists() and path.stat().st_size > 0):      # the file header: capturing has begun
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            raise CaptureError(f"dumpcap did not start: {proc.stderr.read()[-500:] if proc.stderr else ''}")
        time.sleep(0.02)
    time.sleep(0.2)
    try:
        yield path
    finally:
        time.sleep(0.3)                 # the last replies still on their way through the loopback
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()


def judge(pcap: Path, s7: Sequence[int] = (), opcua: Sequence[int] = ()) -> list[Frame]:
    """The frames sent from the `s7` and `opcua` server ports, as tshark decodes them."""
    decode = [a for p in s7 for a in ("-d", f"tcp.port=={p},tpkt")]
    decode += [a for p in opcua for a in ("-d", f"tcp.port=={p},opcua")]
    ports = " || ".join(f"tcp.srcport=={p}" for p in (*s7, *opcua))
    done = subprocess.run(
        ["tshark", "-n", "-r", str(pcap), *decode, "-Y", f"({ports}) && (s7comm || opcua || _ws.malformed)",
         "-T", "fields", "-E", "separator=\t", "-E", "occurrence=a", "-E", "aggregator=|",
         "-e", "frame.number", "-e", "frame.protocols", "-e", "_ws.col.Info", "-e", "_ws.expert.message"],
        capture_output=True, text=True, timeout=60)
    if done.returncode != 0:
        raise CaptureError(f"tshark failed: {done.stderr[-500:]}")
    frames = []
    for line in done.stdout.splitlines():
        number, protocols, info, expert = (line.split("\t") + ["", "", ""])[:4]
        frames.append(Frame(int(number), protocols, info, expert))
    return frames
