"""A null-modem cable for tests: two pty pairs relayed back to back, so that a Modbus slave that opens
a port by its path (modbus-tk's RtuServer) and a master that does too can talk to each other."""
from __future__ import annotations

import os
import select
import threading

from drive_sim.pty import open_pty_pair


class Cable:
    """Two pty pairs relayed back to back: `a.path` for the slave, `b.path` for the master."""

    def __init__(self) -> None:
        self.a, self.b = open_pty_pair(), open_pty_pair()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._relay, daemon=True)
        self._thread.start()

    def _relay(self) -> None:
        ends = {self.a.fd: self.b.fd, self.b.fd: self.a.fd}
        while not self._stop.is_set():
            for src in select.select(list(ends), [], [], 0.05)[0]:
                try:
                    os.write(ends[src], os.read(src, 512))
                except OSError:   # a side not open yet, or closed: the bytes are lost, as on a cable
                    pass

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        self.a.close()
        self.b.close()
