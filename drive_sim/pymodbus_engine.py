"""The drive on pymodbus 3.16's own server and datastore (opt-in: `camdrum drive --engine pymodbus`).

Only pymodbus's documented public API is used: `ModbusSerialServer` with its
`trace_pdu` / `trace_packet` hooks, the `SimDevice` / `SimData` datastore with
its `action` hook, `ExcCodes`, and the public fields of the PDUs the hooks get.

The same `Drive` as the default engine, reached through pymodbus's datastore:
one `SimDevice` (3.16's datastore; `ModbusDeviceContext` and the data blocks are
deprecated shims that convert to it) with a single register block over the whole
address space, so that pymodbus lets every access through to the device's
`action` hook, and the action hands it to the Drive. A refused access returns the
Drive's exception code as an `ExcCodes` member, pymodbus's way for a datastore to
answer with an exception; the profile's codes must therefore be codes pymodbus
knows (checked when the engine is built).

pymodbus's `ModbusSerialServer` (RTU framer) serves the port, with
`broadcast_enable=True` (id 0 is applied to the device and never answered) and
`ignore_missing_devices=True`. In 3.16 that option does not reach a SimDevice
datastore: an unknown id makes `SimCore` raise KeyError, which the request
handler answers with exception 04. So the `trace_pdu` hook, which sees every
decoded request first, drops requests for other ids (returning None means
"nothing to handle"), and feeds the comm-loss watchdog for the others.

What this engine does not do, and the paced engine (`drive_sim.server`) does:
pace the reply to the baud rate, wait t3.5, void frames on a t1.5 gap, answer an
unknown function code with 01 (pymodbus's framer skips bytes it cannot parse),
turnaround delay, fault injection.
"""
from __future__ import annotations

import asyncio
import logging
import os
import threading
import time
from collections import Counter
from dataclasses import dataclass
from typing import Callable

from pymodbus import FramerType
from pymodbus.constants import ExcCodes
from pymodbus.pdu import ModbusPDU
from pymodbus.server import ModbusSerialServer
from pymodbus.simulator import DataType, SimData, SimDevice

from drive_sim.coupling import DrivePlant
from drive_sim.drive import Drive, ModbusError
from drive_sim.pty import PtyPair, open_pty_pair
from drive_sim.server import ModelTicker, write_all
from drive_sim.slave import BROADCAST, describe
from plc import modbus_pdu
from plc.rtu_line import Clock, LineFormat, with_crc

log = logging.getLogger("drive_sim.pymodbus_engine")

ADDRESS_SPACE = 0x10000
"""Registers the device block covers: all of them, so the Drive's rules decide every access."""


def _request_frame(pdu: ModbusPDU) -> bytes | None:
    """The RTU frame of a request pymodbus has decoded, rebuilt from its public fields (for the log).

    pymodbus hands the request over decoded (`trace_pdu`) and its bytes only as they
    arrive, in pieces (`trace_packet`); the PDU's own encoder is not public API. The
    fields `dev_id`, `function_code`, `address`, `count` and `registers` are, and
    `plc.modbus_pdu` turns them back into the bytes. None for function codes it does not know.
    """
    fc = pdu.function_code
    if fc not in (3, 4, 6, 16):
        return None
    values = tuple(pdu.registers) if fc in (6, 16) else ()
    count = len(values) if fc == 16 else pdu.count
    return with_crc(bytes([pdu.dev_id]) + modbus_pdu.encode_request(fc, pdu.address, count, values))


class PymodbusDrive:
    """`drive` as pymodbus device `slave_id`: the datastore action and the request filter."""

    def __init__(self, drive: Drive, model: DrivePlant | None = None, slave_id: int = 1, *,
                 clock: Clock = time.monotonic_ns, tick_ns: int = 10_000_000, verbose: bool = False) -> None:
        if not 1 <= slave_id <= 247:
            raise ValueError(f"slave_id must be 1..247, got {slave_id}")
        for name, code in drive.profile.exceptions.model_dump().items():
            if code not in {int(c) for c in ExcCodes}:
                raise ValueError(f"profile {drive.profile.name}: exceptions.{name} = {code} is not an exception "
                                 f"code pymodbus can send ({', '.join(str(int(c)) for c in ExcCodes)})")
        self.drive, self.slave_id, self.clock, self.verbose = drive, slave_id, clock, verbose
        self.ticker = ModelTicker(model, clock, tick_ns)
        self.stats: Counter[str] = Counter()
        self._request = b""

    def device(self) -> SimDevice:
        """pymodbus's datastore for this drive."""
        block = SimData(0, count=ADDRESS_SPACE, datatype=DataType.REGISTERS)
        return SimDevice(self.slave_id, simdata=[block], action=self.action)

    async def action(self, function_code: int, start_address: int, address: int, count: int,
                     registers: list[int], set_values: list[int] | list[bool] | None) -> ExcCodes | None:
        """pymodbus's SimDevice hook, called for every access: the Drive reads or writes, or refuses."""
        self.ticker.advance_to(self.clock())
        try:
            if set_values is not None:
                self.drive.write_registers(function_code, address, [int(v) for v in set_values])
            elif function_code not in (6, 16):  # FC6/16 read back what they wrote: the block has it
                i = address - start_address
                registers[i:i + count] = self.drive.read_registers(function_code, address, count)
        except ModbusError as err:
            self.stats[f"exception_{err.code:02d}"] += 1
            return ExcCodes(err.code)
        return None

    def trace_packet(self, sending: bool, data: bytes) -> bytes:
        """pymodbus's hook on the bytes: logs each reply frame as it goes out."""
        if sending and self.verbose:
            log.info("tx %s  %s", data.hex(" "), describe(data, self.drive.profile, self._request))
        return data

    def trace_pdu(self, sending: bool, pdu: ModbusPDU) -> ModbusPDU | None:
        """pymodbus's hook on every decoded request and every reply: drop other ids, feed the watchdog, log."""
        if sending:
            self.stats["replies"] += 1
            if pdu.function_code & modbus_pdu.EXCEPTION_FLAG:
                self.stats["exceptions"] += 1
            return pdu
        self.stats["frames"] += 1
        if self.verbose:
            frame = _request_frame(pdu)
            self._request = frame or b""
            log.info("rx %s  %s", frame.hex(" ") if frame else f"id {pdu.dev_id} FC{pdu.function_code}",
                     describe(frame, self.drive.profile) if frame else "(not a function code the drive serves)")
        if pdu.dev_id not in (self.slave_id, BROADCAST):
            self.stats["other_id"] += 1
            if self.verbose:
                log.info("   (no reply)")
            return None
        self.drive.note_request(self.clock())
        self.stats["broadcast" if pdu.dev_id == BROADCAST else "requests"] += 1
        return pdu


@dataclass
class PtyCable:
    """Two pty pairs joined back to back, like two USB adapters on one RS-485 pair.

    pymodbus's server opens a port by its path, and so does the Modbus master; a
    single pty pair has only one path. The drive's server opens `drive_path`, the
    master `master_path`; bytes are relayed unchanged between the two controlling sides.
    """

    drive_end: PtyPair
    master_end: PtyPair

    @classmethod
    def open(cls) -> "PtyCable":
        return cls(open_pty_pair(), open_pty_pair())

    @property
    def drive_path(self) -> str:
        return self.drive_end.path

    @property
    def master_path(self) -> str:
        return self.master_end.path

    def attach(self, loop: asyncio.AbstractEventLoop) -> None:
        a, b = self.drive_end.fd, self.master_end.fd
        loop.add_reader(a, self._relay, a, b)
        loop.add_reader(b, self._relay, b, a)

    def detach(self, loop: asyncio.AbstractEventLoop) -> None:
        for fd in (self.drive_end.fd, self.master_end.fd):
            loop.remove_reader(fd)

    @staticmethod
    def _relay(src: int, dst: int) -> None:
        try:
            data = os.read(src, 512)
        except (BlockingIOError, InterruptedError):
            return
        write_all(dst, data)

    def close(self) -> None:
        self.drive_end.close()
        self.master_end.close()


async def serve_async(engine: PymodbusDrive, port: str, line: LineFormat, stop: threading.Event,
                      on_ready: Callable[[str], None] | None = None, cable: PtyCable | None = None) -> None:
    """Serve `engine` with pymodbus's serial server on `port` until `stop` is set.

    `port` is a device path, or socket://HOST:PORT, on which pymodbus listens for
    TCP connections carrying RTU frames. Once the port is open, `on_ready` gets the
    address a master should use (with the real TCP port if PORT was 0). The model
    is stepped every tick meanwhile.
    """
    loop = asyncio.get_running_loop()
    if cable is not None:
        cable.attach(loop)
    server = ModbusSerialServer(engine.device(), framer=FramerType.RTU, port=port, baudrate=line.baud,
                                parity=line.parity, stopbits=line.stop_bits, bytesize=line.data_bits,
                                ignore_missing_devices=True, broadcast_enable=True, trace_pdu=engine.trace_pdu,
                                trace_packet=engine.trace_packet)
    try:
        try:
            await server.serve_forever(background=True)
        except RuntimeError as exc:
            raise OSError(f"pymodbus could not open {port}: {exc}") from None
        if on_ready is not None:
            if port.startswith("socket://"):
                host, tcp_port = server.transport.sockets[0].getsockname()[:2]
                port = f"socket://{host}:{tcp_port}"
            on_ready(cable.master_path if cable is not None else port)
        ticker, clock = engine.ticker, engine.clock
        while not stop.is_set():
            ticker.poll()
            await asyncio.sleep(min(max(0, ticker.next_ns - clock()) / 1e9, 0.05))
    finally:
        await server.shutdown()
        if cable is not None:
            cable.detach(loop)


def serve(engine: PymodbusDrive, port: str, line: LineFormat, stop: threading.Event,
          on_ready: Callable[[str], None] | None = None, cable: PtyCable | None = None) -> None:
    """`serve_async` in its own event loop (blocks until `stop` is set)."""
    asyncio.run(serve_async(engine, port, line, stop, on_ready, cable))
