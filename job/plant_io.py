"""The I/O drivers: the process image <-> the simulated bench, or a real drive's bench.

`PlantIO` (the emulated drive and a plant): at the output-image write the relays
(%Q0.0 air valve, %Q0.1 fan outlet, %Q0.2 motor-casing fan) are latched for the
plant. At the input-image read the drive and the plant are advanced to the
cycle's time; the drum's whole revolutions feed HSC1 (%ID1000) and the four
thermocouples go to %IW96..%IW102 as the SM 1231 reports them: INT in 0.1 °C,
32767 for a broken wire.

`FieldIO` (a real drive on --port): no plant. HSC1 counts what a rotation
source gives (`job.rotation_source`), and the thermocouple inputs read 0.

In both, `rotations` (a rotation source) replaces the plant's pulse when given,
and `thermocouples` (channel 0-3 -> raw value) holds scripted readings that
replace what the channel would report, as a fake sensor on the terminals would.
"""
from __future__ import annotations

import contextlib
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


class _HscInput:
    """Whole revolutions since start -> HSC1 pulses (the drum does not reverse)."""

    def __init__(self, hsc: HSC | None, start: int = 0) -> None:
        self.hsc = hsc or HSC("HSC1")
        self._counted = start

    def count_to(self, whole: int) -> None:
        if whole > self._counted:
            self.hsc.pulses(whole - self._counted)
            self._counted = whole


class PlantIO:
    """An `IODriver` over a `DrivePlant`; `state` is the plant's last report."""

    def __init__(self, drive_plant: DrivePlant, hsc: HSC | None = None, lock=None, rotations=None) -> None:
        """`lock`: held while advancing, when another thread (the RTU server) also touches the drive."""
        self.drive_plant = drive_plant
        self.lock = lock
        self.rotations = rotations
        self.relays = Relays()
        self.state: PlantState = drive_plant.state
        self.thermocouples: dict[int, int] = {}
        self._input = _HscInput(hsc, 0 if rotations else math.floor(self.state.drum_revolutions))
        self.hsc = self._input.hsc

    def rest_to(self, now_ns: int) -> None:
        """Bring the drive and the plant, at rest, to `now_ns` in one step: the CPU's start-up time."""
        with self.lock or contextlib.nullcontext():
            self.state = self.drive_plant.rest_to(max(now_ns, self.drive_plant.t_ns))

    def write_outputs(self, q: bytes, now_ns: int) -> None:
        b = q[0]
        self.relays = Relays(air_valve=bool(b & 1), fan_outlet=bool(b & 2), motor_fan=bool(b & 4))

    def read_inputs(self, i: bytearray, now_ns: int) -> None:
        with self.lock or contextlib.nullcontext():
            self.state = self.drive_plant.advance_to(max(now_ns, self.drive_plant.t_ns), self.relays)
        if self.rotations is None:
            self._input.count_to(math.floor(self.state.drum_revolutions))
        else:
            self._input.count_to(self.rotations.revolutions(now_ns))
        for n, (addr, c) in enumerate(zip(TC_ADDRESSES, self.state.thermocouples_c)):
            struct.pack_into(">h", i, addr, self.thermocouples.get(n, sm1231_raw(c)))
        self.hsc.publish(i)


class FieldIO:
    """A real drive with no simulated plant: HSC1 from a rotation source, thermocouples only if scripted."""

    class _Still:
        drum_hz = 0.0

    def __init__(self, rotations) -> None:
        self.rotations = rotations
        self.state = self._Still()
        self.thermocouples: dict[int, int] = {}
        self._input = _HscInput(None)
        self.hsc = self._input.hsc

    def write_outputs(self, q: bytes, now_ns: int) -> None:
        pass

    def read_inputs(self, i: bytearray, now_ns: int) -> None:
        self._input.count_to(self.rotations.revolutions(now_ns))
        for n, addr in enumerate(TC_ADDRESSES):
            struct.pack_into(">h", i, addr, self.thermocouples.get(n, 0))
        self.hsc.publish(i)
