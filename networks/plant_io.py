"""The I/O driver of the simulated bench: process image <-> drive and plant.

At the output-image write the relays (%Q0.0 air valve, %Q0.1 fan outlet,
%Q0.2 motor-casing fan) are latched for the plant. At the input-image read the
drive and the plant are advanced to the cycle's time; the drum's whole
revolutions feed HSC1 (%ID1000) and the four thermocouples go to %IW96..%IW102
as the SM 1231 reports them: INT in 0.1 °C, 32767 for a broken wire.
"""
from __future__ import annotations

import math
import struct

from drive_sim.coupling import DrivePlant
from drive_sim.plant_api import PlantState, Relays
from plc.instructions.hsc import HSC

TC_ADDRESSES = (96, 98, 100, 102)
WIRE_BREAK = 32767


def sm1231_raw(celsius: float | None) -> int:
    """SM 1231 TC value for a reading [°C]: 0.1 °C per count, 32767 for a broken wire, saturating."""
    if celsius is None:
        return WIRE_BREAK
    return max(-32768, min(32767, round(celsius * 10)))


class PlantIO:
    """An `IODriver` over a `DrivePlant`; `state` is the plant's last report."""

    def __init__(self, drive_plant: DrivePlant, hsc: HSC | None = None, lock=None) -> None:
        """`lock`: held while advancing, when another thread (the RTU server) also touches the drive."""
        self.drive_plant = drive_plant
        self.lock = lock
        self.hsc = hsc or HSC("HSC1")
        self.relays = Relays()
        self.state: PlantState = drive_plant.state
        self._counted = math.floor(self.state.drum_revolutions)

    def write_outputs(self, q: bytes, now_ns: int) -> None:
        b = q[0]
        self.relays = Relays(air_valve=bool(b & 1), fan_outlet=bool(b & 2), motor_fan=bool(b & 4))

    def read_inputs(self, i: bytearray, now_ns: int) -> None:
        if self.lock is None:
            self.state = self.drive_plant.advance_to(max(now_ns, self.drive_plant.t_ns), self.relays)
        else:
            with self.lock:
                self.state = self.drive_plant.advance_to(max(now_ns, self.drive_plant.t_ns), self.relays)
        whole = math.floor(self.state.drum_revolutions)
        if whole > self._counted:
            self.hsc.pulses(whole - self._counted)  # one pulse per revolution; the drum does not reverse
        self._counted = max(self._counted, whole)
        for addr, c in zip(TC_ADDRESSES, self.state.thermocouples_c):
            struct.pack_into(">h", i, addr, sm1231_raw(c))
        self.hsc.publish(i)
