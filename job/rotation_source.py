"""Where HSC1's once-per-revolution count comes from (``camdrum run --rotations``).

On the bench the drum's pulse sensor is wired to the CPU's HSC input. On a PC
the pulses must come from something real:

- ``plant``: the simulated drum (the default with the emulated drive);
- ``modbus:DEVICE:ID:REGISTER``: a Modbus I/O module, over RTU on a serial
  device (``/dev/ttyUSB1``, ``/dev/ttyUSB1@19200``; 8N1) or over TCP
  (``tcp://host:port``), read with pymodbus's client. REGISTER is in the S7
  numbering: ``10001``.. a digital input with the pulse on it (each rising
  edge is a revolution; it must stay high longer than one poll), ``30001``..
  an input register or ``40001``.. a holding register counting the pulses
  (16 bits, or ``/32`` for 32 bits in two registers, high word first; the
  counter may roll over, and a jump no drum could make is taken as the module
  restarting its counter, counted in `counter_resets`, not as revolutions);
- ``estimate``: revolutions integrated from the drive's output frequency as the
  PLC reads it back (Drive_Output_Hz / 16.1 Hz per drum Hz, eq. 1.26). No
  pulse is counted: the output and the JSON call it an estimate;
- ``none``: nothing counts; the count stays at 0 (the default with ``--port``,
  which warns).

Each source gives whole revolutions since the run started; the I/O driver turns
them into HSC pulses, so HSC semantics (a DInt in %ID1000 that rolls over) do not
change. A Modbus source polls in its own thread and the scan only reads its
latest total, so a slow or dead module never stalls the scan.
"""
from __future__ import annotations

import logging
import math
import re
import threading
import time
from dataclasses import dataclass
from typing import Callable

from rig.constants import SUPPLY_HZ_PER_DRUM_HZ

SPEC_HELP = ("plant | estimate | none | modbus:DEVICE:ID:REGISTER "
             "(DEVICE a serial device[@baud] or tcp://host:port; REGISTER 10001.. input, "
             "30001.. input register, 40001.. holding register, '/32' for a 32-bit counter)")


# pymodbus's client logs a failed connect ("Connection to (host, port) failed") through the
# "pymodbus" logger, which with no handler reaches stderr by Python's last resort, ahead of our
# own message on the same failure. Kept off stderr here as `plc.modbus_link` does for the drive's
# link, so this module is quiet however it is imported.
logging.getLogger("pymodbus").addHandler(logging.NullHandler())

MAX_DRUM_HZ = 10.0
"""More revolutions per second than this (120 km/h) is not the drum turning: a counter that was reset."""


class RotationSourceError(ValueError):
    """A rotation source that cannot be used: says what was given and what was expected."""


@dataclass(frozen=True)
class ModbusPoint:
    """One input or counter of a Modbus I/O module."""

    device: str
    unit: int
    register: int
    """S7 numbering: 10001.. inputs, 30001.. input registers, 40001.. holding registers."""
    words: int = 1
    baud: int = 9600

    @property
    def table(self) -> str:
        return {1: "input", 3: "input register", 4: "holding register"}[self.register // 10000]

    @property
    def address(self) -> int:
        """The 0-based PDU address."""
        return self.register % 10000 - 1

    @property
    def tcp(self) -> tuple[str, int] | None:
        m = re.fullmatch(r"tcp://([^:/]+):(\d+)", self.device)
        return (m[1], int(m[2])) if m else None

    def __str__(self) -> str:
        width = " (32-bit)" if self.words == 2 else ""
        where = self.device if self.tcp else f"{self.device} at {self.baud} Bd 8N1"
        return f"{self.table} {self.register}{width} of unit {self.unit} on {where}"


def parse_modbus(text: str) -> ModbusPoint:
    """``modbus:DEVICE:ID:REGISTER`` -> a ModbusPoint; RotationSourceError saying what is wrong."""
    body = text[len("modbus:"):]
    parts = body.rsplit(":", 2)
    if len(parts) != 3 or not parts[0]:
        raise RotationSourceError(f"--rotations {text!r}: expected modbus:DEVICE:ID:REGISTER")
    device, unit_text, reg_text = parts
    if not unit_text.isdigit() or not 1 <= int(unit_text) <= 247:
        raise RotationSourceError(f"--rotations {text!r}: the unit id {unit_text!r} is not 1..247")
    m = re.fullmatch(r"(\d{5})(/32)?", reg_text)
    if not m or int(m[1]) // 10000 not in (1, 3, 4) or int(m[1]) % 10000 == 0:
        raise RotationSourceError(f"--rotations {text!r}: the register {reg_text!r} is not 10001.. (input), "
                                  "30001.. (input register) or 40001.. (holding register), optionally with /32")
    words = 2 if m[2] else 1
    if words == 2 and int(m[1]) // 10000 == 1:
        raise RotationSourceError(f"--rotations {text!r}: '/32' is for counter registers, not an input")
    baud = 9600
    if device.startswith("tcp://"):
        if not re.fullmatch(r"tcp://[^:/]+:\d+", device):
            raise RotationSourceError(f"--rotations {text!r}: expected tcp://host:port, got {device!r}")
    elif "@" in device:
        device, _, baud_text = device.rpartition("@")
        if not baud_text.isdigit() or not 300 <= int(baud_text) <= 115200:
            raise RotationSourceError(f"--rotations {text!r}: the baud rate {baud_text!r} is not 300..115200")
        baud = int(baud_text)
    return ModbusPoint(device, int(unit_text), int(m[1]), words, baud)


PLANT_LABEL = "plant: the simulated drum's once-per-revolution pulse"


class NoRotations:
    """Nothing counts rotations: the count stays at 0."""

    kind, estimate = "none", False
    label = "none: nothing counts rotations, so the count stays at 0 and the program cannot complete"

    def revolutions(self, now_ns: int) -> int:
        return 0

    def status(self) -> dict:
        return {}

    def close(self) -> None:
        pass


class EstimatedRotations:
    """Revolutions integrated from the drive's read-back output frequency: an estimate, not a count.

    `read_hz()` gives the latest Drive_Output_Hz the PLC read (it refreshes once per
    read cycle, about every 0.2 s at 9600 Bd). Each call adds |Hz| / 16.1 x the
    time since the previous call, with the frequency known at that previous call.
    """

    kind, estimate = "estimate", True
    label = "ESTIMATE: integrated from the drive's read-back output frequency (no pulse is counted)"

    def __init__(self, read_hz: Callable[[], float]) -> None:
        self.read_hz = read_hz
        self.drum_revolutions = 0.0
        self._t_ns: int | None = None
        self._hz = 0.0

    def revolutions(self, now_ns: int) -> int:
        if self._t_ns is not None:
            self.drum_revolutions += abs(self._hz) / SUPPLY_HZ_PER_DRUM_HZ * (now_ns - self._t_ns) / 1e9
        self._t_ns, self._hz = now_ns, float(self.read_hz())
        return math.floor(self.drum_revolutions)

    def status(self) -> dict:
        return {"drum_revolutions": round(self.drum_revolutions, 3)}

    def close(self) -> None:
        pass


class ModbusRotations:
    """Pulses from an input, or a counter register, of a Modbus I/O module, polled in a worker thread."""

    kind, estimate = "modbus", False

    def __init__(self, point: ModbusPoint, timeout_s: float = 1.0, period_s: float | None = None) -> None:
        self.point = point
        self.label = f"modbus: {point}"
        self.timeout_s = timeout_s
        self.period_s = period_s if period_s is not None else (0.005 if point.table == "input" else 0.05)
        self.polls = self.errors = self.counter_resets = 0
        self.last_error: str | None = None
        self._total = 0
        self._last: int | None = None
        self._last_s = 0.0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._client = self._make_client()
        self._thread: threading.Thread | None = None

    def _make_client(self):
        from pymodbus.client import ModbusSerialClient, ModbusTcpClient

        tcp = self.point.tcp
        if tcp:
            return ModbusTcpClient(tcp[0], port=tcp[1], timeout=self.timeout_s, retries=0)
        return ModbusSerialClient(self.point.device, baudrate=self.point.baud, bytesize=8, parity="N",
                                  stopbits=1, timeout=self.timeout_s, retries=0)

    def start(self) -> None:
        """Read once, so a wrong device, id or register is told now; then poll in the background."""
        self._poll_once()
        if self.last_error is not None:
            self._client.close()
            raise RotationSourceError(f"--rotations: no reading from the {self.point}: {self.last_error}")
        self._thread = threading.Thread(target=self._work, name="rotations-modbus", daemon=True)
        self._thread.start()

    def _read(self) -> int:
        from pymodbus.exceptions import ModbusException

        p, c = self.point, self._client
        if not c.connected and not c.connect():
            raise ConnectionError("cannot connect")
        try:
            if p.table == "input":
                rr = c.read_discrete_inputs(p.address, count=1, device_id=p.unit)
            elif p.table == "input register":
                rr = c.read_input_registers(p.address, count=p.words, device_id=p.unit)
            else:
                rr = c.read_holding_registers(p.address, count=p.words, device_id=p.unit)
        except ModbusException as exc:
            raise ConnectionError(str(exc).strip()) from None
        if rr.isError():
            code = getattr(rr, "exception_code", None)
            raise ConnectionError(f"exception {code:02d} from the module" if code else "an error reply")
        if p.table == "input":
            return int(bool(rr.bits[0]))
        return rr.registers[0] << 16 | rr.registers[1] if p.words == 2 else rr.registers[0]

    def _poll_once(self) -> None:
        try:
            value = self._read()
        except (ConnectionError, OSError, AttributeError, IndexError) as exc:
            with self._lock:
                self.errors += 1
                self.last_error = str(exc) or type(exc).__name__
            return
        now_s = time.monotonic()
        with self._lock:
            self.polls += 1
            self.last_error = None
            if self._last is not None:
                if self.point.table == "input":
                    self._total += int(value and not self._last)  # a rising edge is one revolution
                else:
                    step = (value - self._last) % (1 << 16 * self.point.words)  # the counter rolls over
                    if step <= MAX_DRUM_HZ * (now_s - self._last_s) + 2:
                        self._total += step
                    else:  # the module restarted its counter: count on from its new value
                        self.counter_resets += 1
            self._last, self._last_s = value, now_s

    def _work(self) -> None:
        while not self._stop.is_set():
            t0 = time.monotonic()
            self._poll_once()
            self._stop.wait(max(0.0, self.period_s - (time.monotonic() - t0)) if self.last_error is None
                            else max(self.period_s, 0.5))

    def revolutions(self, now_ns: int) -> int:
        with self._lock:
            return self._total

    def status(self) -> dict:
        with self._lock:
            return {"polls": self.polls, "errors": self.errors, "last_error": self.last_error,
                    "counter_resets": self.counter_resets}

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2 * self.timeout_s + 1)
        self._client.close()


def make_source(spec: str | None, *, emulated: bool, read_hz: Callable[[], float]):
    """The source `spec` names (None: the plant with the emulated drive, none with a real one).

    None stands for the plant, which the I/O driver reads itself. A Modbus source
    is started (one reading taken) before it is returned.
    """
    spec = spec if spec is not None else ("plant" if emulated else "none")
    if spec == "plant":
        if not emulated:
            raise RotationSourceError("--rotations plant: there is no simulated drum with --port "
                                      f"(expected {SPEC_HELP})")
        return None
    if spec == "none":
        return NoRotations()
    if spec == "estimate":
        return EstimatedRotations(read_hz)
    if spec.startswith("modbus:"):
        source = ModbusRotations(parse_modbus(spec))
        source.start()
        return source
    raise RotationSourceError(f"--rotations {spec!r}: expected {SPEC_HELP}")
