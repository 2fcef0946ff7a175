"""A relay that delivers bytes as a USB serial adapter does: in chunks, with pauses between them.

An FTDI-style adapter buffers what it receives and hands it to the host every
latency-timer tick (1-16 ms), so one frame's bytes reach the host in pieces, with
gaps longer than t1.5 and t3.5 that were never on the wire. `ChunkingRelay` sits
between a Modbus master and a pty the drive serves (`camdrum drive --pty`): it makes a
pty pair of its own, whose path the master opens, and forwards each direction in
random chunks of `chunk` bytes with a random pause of `pause_ms` before each chunk,
from a seeded generator, so a run can be repeated. Used by the suite
(`tests/drive/test_drive_usb_relay.py`) and by `camdrum bench drive`.
"""
from __future__ import annotations

import os
import random
import select
import threading
import time
import tty

from drive_sim.pty import open_pty_pair
from drive_sim.server import write_all


class ChunkingRelay:
    """Forwards bytes between a new pty (`path`, for the master) and `peer_path`, chunked both ways."""

    def __init__(self, peer_path: str, *, chunk: tuple[int, int] = (1, 8), pause_ms: tuple[float, float] = (1, 16),
                 seed: int = 0) -> None:
        self.pair = open_pty_pair()
        self.peer = os.open(peer_path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        tty.setraw(self.peer)
        self.chunk, self.pause_ms = chunk, pause_ms
        self.stop = threading.Event()
        self.chunks = {"requests": 0, "replies": 0}
        """Chunks forwarded in each direction."""
        rng = random.Random(seed)
        self.threads = [
            threading.Thread(target=self._pump, args=(self.pair.fd, self.peer, "requests", random.Random(rng.random())),
                             name="relay-requests", daemon=True),
            threading.Thread(target=self._pump, args=(self.peer, self.pair.fd, "replies", random.Random(rng.random())),
                             name="relay-replies", daemon=True),
        ]
        for t in self.threads:
            t.start()

    @property
    def path(self) -> str:
        """The pty path the master opens, as it would /dev/ttyUSB0."""
        return self.pair.path

    def _pump(self, src: int, dst: int, direction: str, rng: random.Random) -> None:
        buf = bytearray()
        while not self.stop.is_set():
            if not buf and not select.select([src], [], [], 0.1)[0]:
                continue
            time.sleep(rng.uniform(*self.pause_ms) / 1000)   # the adapter's tick: what came meanwhile waits
            try:
                while select.select([src], [], [], 0)[0] and (data := os.read(src, 4096)):
                    buf += data
            except BlockingIOError:
                pass
            except OSError:  # a side closed: nothing more to relay
                return
            if not buf:
                continue
            n = rng.randint(*self.chunk)
            try:
                write_all(dst, bytes(buf[:n]))
            except OSError:
                return
            del buf[:n]
            self.chunks[direction] += 1

    def close(self) -> None:
        self.stop.set()
        for t in self.threads:
            t.join(timeout=1)
        os.close(self.peer)
        self.pair.close()

    def __enter__(self) -> ChunkingRelay:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()
