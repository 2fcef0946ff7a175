"""A linked pseudo-terminal pair made with os.openpty (no socat).

The emulator keeps the controlling (master) side as a plain file descriptor; the
Modbus master opens the slave side by its path, e.g. /dev/pts/7, as it would a
USB-RS485 adapter. Both sides are put in raw mode so no byte is translated or
echoed. The slave side stays open in the emulator as well, so that a master
closing and reopening the path does not hang up the pair.
Pseudo-terminals ignore the baud rate and here refuse even parity: use 8N1 on them
and let `drive_sim.server` pace the bytes.
"""
from __future__ import annotations

import os
import tty
from dataclasses import dataclass


@dataclass
class PtyPair:
    fd: int
    """The emulator's end (pty master)."""
    peer_fd: int
    """The other end, kept open; the Modbus master opens `path` instead."""
    path: str
    """Path for the Modbus master to open."""

    def close(self) -> None:
        for fd in (self.fd, self.peer_fd):
            try:
                os.close(fd)
            except OSError:
                pass


def open_pty_pair() -> PtyPair:
    master, slave = os.openpty()
    tty.setraw(slave)
    tty.setraw(master)
    os.set_blocking(master, False)
    return PtyPair(master, slave, os.ttyname(slave))
