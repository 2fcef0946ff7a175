"""The RS232 cable between the PLC's port and the emulated drive, with the faults a trainer scripts.

Every frame the PLC sends reaches the drive's RTU slave through `handle_frame`,
on the in-process link (virtual time) or from the pty server (real time):

- ``cut cable``: nothing passes either way. The drive hears no requests, so its
  comm-loss watchdog stops it and latches a fault; the PLC gets no replies.
- ``silence drive``: the drive still hears each request and acts on it (a stop
  still stops it, and its watchdog stays fed) but never answers, like a drive
  whose transmitter has failed.
- ``restore cable`` / ``restore drive`` end them.
- ``drive trip`` / ``drive local`` / ``drive stop``: the drive stops by itself while the
  PLC believes it runs: it trips (a fault, latched until reset), it is switched to local
  control at its front, or a stop comes from elsewhere (its run command is lost).

`lock` (real time) is held while the slave works, because the CPU's I/O also
advances the drive from another thread.
"""
from __future__ import annotations

import contextlib
import threading
from collections import Counter

from drive_sim.slave import RtuSlave


class SerialLine:
    def __init__(self, slave: RtuSlave, lock: threading.Lock | None = None) -> None:
        self.slave = slave
        self.lock = lock or contextlib.nullcontext()
        self.cut = False
        self.drive_silent = False
        self.lost = Counter()
        """Frames that went nowhere: `cut` (requests), `silent` (replies the drive did not send)."""

    @property
    def profile(self):
        return self.slave.profile

    def handle_frame(self, frame: bytes, now_ns: int):
        if self.cut:
            self.lost["cut"] += 1
            return None
        with self.lock:
            reply = self.slave.handle_frame(frame, now_ns)
        if self.drive_silent and reply is not None:
            self.lost["silent"] += 1
            return None
        return reply

    def apply(self, verb: str, target: str) -> None:
        """A scripted action: ``cut cable``, ``silence drive``, ``restore cable|drive``, ``drive trip|local|stop``."""
        if verb == "drive":
            with self.lock:
                self.slave.drive.stop_by_itself(target)
        elif verb == "cut":
            self.cut = True
        elif verb == "silence":
            self.drive_silent = True
        elif verb == "restore" and target == "cable":
            self.cut = False
        elif verb == "restore" and target == "drive":
            self.drive_silent = False
        else:
            raise ValueError(f"the serial line cannot {verb} {target}")
