"""Wireshark as the judge of the doors' bytes: capture loopback traffic, let tshark decode it.

`capture(ports)` records the loopback traffic of those TCP ports with dumpcap while its
block runs; `judge(pcap, s7=[...], opcua=[...])` has tshark decode it (S7 ports as
ISO-on-TCP, OPC UA ports as OPC UA binary) and returns every frame the server sent,
with what Wireshark's dissectors say of it. A frame is a problem when the dissector
calls it malformed, or names anything in it unknown. Wireshark's dissectors were
written from real CPUs' traffic, by people who never saw this code.

`exercise_s7` and `exercise_opcua` make every request the doors support (and some they
refuse) through python-snap7 and asyncua, for the suite's capture and the bench's
`tshark_malformed`. Capturing needs root (or dumpcap's capabilities); `unavailable()`
says why it cannot run.
"""
from __future__ import annotations

import asyncio
import os
import shutil
import signal
import socket
import struct
import subprocess
import tempfile
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from plc.comm import s7pdu

CONNECTION_REQUEST = bytes.fromhex("0300001611e00000000100c0010ac1020100c2020101")
"""COTP connection request to rack 0, slot 1."""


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


# -- the requests ----------------------------------------------------------------------------

def iso_exchange(sock: socket.socket, pdu: bytes) -> bytes:
    """Send one S7 PDU over ISO-on-TCP and return the S7 PDU of the reply."""
    sock.sendall(struct.pack(">BBH", 3, 0, 7 + len(pdu)) + b"\x02\xf0\x80" + pdu)
    head = sock.recv(4, socket.MSG_WAITALL)
    return sock.recv(struct.unpack(">H", head[2:])[0] - 4, socket.MSG_WAITALL)[3:]


def iso_connect(port: int, host: str = "127.0.0.1") -> socket.socket:
    sock = socket.create_connection((host, port), timeout=5)
    sock.sendall(CONNECTION_REQUEST)
    if sock.recv(64)[5:6] != b"\xd0":
        sock.close()
        raise CaptureError("no connection confirm")
    return sock


def setup_job(amq_calling: int, amq_called: int, pdu: int) -> bytes:
    return struct.pack(">BBHHHHBBHHH", 0x32, 1, 0, 1, 8, 0, 0xF0, 0, amq_calling, amq_called, pdu)


def exercise_s7(port: int, host: str = "127.0.0.1") -> int:
    """python-snap7 through each of its requests, answered or refused, then a small PDU asked for
    and a request over it; returns how many replies there should be."""
    import snap7
    from snap7.error import S7Error
    from snap7.type import Area, Block, WordLen

    c = snap7.Client()
    c.connect(host, 0, 1, port)
    c.use_optimizer = False
    calls = [
        lambda: c.read_area(Area.MK, 0, 30, 2), lambda: c.db_read(2, 0, 8), lambda: c.read_area(Area.PE, 0, 0, 1),
        lambda: c.read_multi_vars([{"area": Area.MK, "start": 30, "size": 2},
                                   {"area": Area.DB, "db_number": 2, "start": 8, "size": 2}]),
        lambda: c.write_area(Area.MK, 0, 20, bytearray(struct.pack(">i", 77))),
        lambda: c.write_area(Area.MK, 0, 80, bytearray([0]), WordLen.Bit),
        lambda: c.db_read(9, 0, 2), lambda: c.read_area(Area.MK, 0, 8190, 4),
        c.get_cpu_info, c.get_order_code, c.get_cp_info, c.get_protection, c.read_szl_list,
        *(lambda i=i, x=x: c.read_szl(i, x) for i, x in ((0x0011, 0), (0x0111, 7), (0x001C, 0), (0x011C, 5),
                                                         (0x0131, 1), (0x0232, 4), (0x0424, 0), (0x0019, 0),
                                                         (0x0F11, 0), (0x00A0, 0))),
        c.get_plc_datetime, lambda: c.get_block_info(Block.DB, 2), c.list_blocks, c.plc_stop, c.plc_hot_start,
    ]
    for call in calls:
        try:
            call()
        except (S7Error, RuntimeError):
            pass                                   # a refusal is a reply too: it must decode as well
    c.disconnect()
    with iso_connect(port, host) as sock:
        iso_exchange(sock, setup_job(8, 8, 32))
        iso_exchange(sock, s7pdu.read_job(5, [(0x02, 1, 0, 0x83, k, 0) for k in range(3)]))
    return len(calls) + 2


def exercise_opcua(url: str, node: str, writable: str) -> int:
    """asyncua, anonymous on the None endpoint: browse, read (also the user's rights), a refused
    write, a subscription; returns the least number of replies there should be."""
    from asyncua import Client, ua

    async def session() -> None:
        async with Client(url) as client:
            target = client.get_node(writable)
            await target.read_value()
            await target.read_attribute(ua.AttributeIds.UserAccessLevel)
            await client.nodes.objects.get_children()
            try:
                await target.write_value(ua.DataValue(ua.Variant(await target.read_value())))
            except ua.UaStatusCodeError:
                pass                                # anonymous: BadUserAccessDenied, a reply all the same
            sub = await client.create_subscription(100, None)
            await sub.subscribe_data_change(client.get_node(node))
            await asyncio.sleep(0.5)
            await sub.delete()

    asyncio.run(session())
    return 8
