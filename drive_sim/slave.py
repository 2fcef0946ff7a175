"""The drive's Modbus RTU slave: one complete frame in, one reply (or silence) out.

What a real RS-485 slave does, and pymodbus's server does not by default:
- a frame with a bad CRC, or addressed to another id, is ignored: no reply
  (pymodbus 3.16's server answers unknown ids by default, with exception 0x0B);
- broadcast (id 0) writes are applied and never answered; broadcast reads ignored;
- a frame whose length does not fit its function code, or longer than 256
  bytes, is a framing error: ignored;
- a well-formed request the drive refuses gets an exception reply:
  01 unknown function, 02 address outside the profile's access rules, 03 bad
  quantity or value, and the profile's codes for "not in bus mode" and "faulted".
The PDUs are decoded and encoded by `plc.modbus_pdu` and the CRC is
`plc.rtu_line`'s, the same code as the PLC's master. Framing in time
(t1.5/t3.5) is the transport's job (`drive_sim.server`); here a frame is
already delimited.
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from drive_sim.drive import Drive, ModbusError
from drive_sim.faults import FaultKind, Faults
from rig.profile import S7_HOLDING_BASE, S7_INPUT_BASE, Profile
from plc import modbus_pdu as pdus
from plc.modbus_pdu import ILLEGAL_DATA_VALUE as ILLEGAL_VALUE
from plc.modbus_pdu import ILLEGAL_FUNCTION, Pdu, PduError
from plc.rtu_line import MAX_ADU_BYTES, MIN_ADU_BYTES, crc_ok, with_crc

SERVED = (3, 4, 6, 16)
"""The function codes the drive answers; any other well-formed request gets exception 01."""
BROADCAST = 0


@dataclass(frozen=True)
class Reply:
    """A reply frame and how long after the end of the request it starts [ns]."""

    frame: bytes
    delay_ns: int
    """Turnaround plus any injected lateness; the wire's t3.5 is the transport's."""


def _decode_request(pdu: bytes) -> Pdu | None:
    """The request for FC3/4/6/16, None for other function codes; `PduError` if malformed."""
    if pdu[0] not in SERVED:
        return None
    return pdus.decode_request(pdu)


class RtuSlave:
    """Answers RTU request frames for `drive` as slave `slave_id`; see the module docstring for the rules."""

    def __init__(self, drive: Drive, slave_id: int = 1, faults: Faults | None = None,
                 turnaround_ns: int = 0) -> None:
        if not 1 <= slave_id <= 247:
            raise ValueError(f"slave_id must be 1..247, got {slave_id}")
        if turnaround_ns < 0:
            raise ValueError(f"turnaround_ns must be >= 0, got {turnaround_ns}")
        self.drive = drive
        self.slave_id = slave_id
        self.faults = faults or Faults()
        self.turnaround_ns = turnaround_ns
        self.stats: Counter[str] = Counter()

    @property
    def profile(self) -> Profile:
        return self.drive.profile

    def handle_frame(self, frame: bytes, now_ns: int) -> Reply | None:
        """The reply to one delimited RTU frame received at `now_ns`, or None for silence."""
        self.stats["frames"] += 1
        if not MIN_ADU_BYTES <= len(frame) <= MAX_ADU_BYTES:
            self.stats["too_short" if len(frame) < MIN_ADU_BYTES else "too_long"] += 1
            return None
        if not crc_ok(frame):
            self.stats["bad_crc"] += 1
            return None
        sid, pdu = frame[0], frame[1:-2]
        if sid not in (self.slave_id, BROADCAST):
            self.stats["other_id"] += 1
            return None
        if pdu[0] == 0 or pdu[0] & pdus.EXCEPTION_FLAG:
            self.stats["bad_function"] += 1  # not a request function code: nothing sensible to answer
            return None
        try:
            req = _decode_request(pdu)
        except PduError:
            self.stats["framing"] += 1
            return None
        self.drive.note_request(now_ns)  # a valid request, even one the drive refuses, proves the link
        if sid == BROADCAST:
            self.stats["broadcast"] += 1
            if req is not None and req.function in (6, 16):
                self._execute(req)  # an exception is swallowed: broadcasts are never answered
            return None
        self.stats["requests"] += 1
        fault = self.faults.draw()
        if fault is FaultKind.exception_reply:
            body = self.faults.exception_pdu(pdu[0])
        elif req is None:
            body = pdus.encode_exception(pdu[0], ILLEGAL_FUNCTION)
        else:
            body = self._execute(req)
        if body[0] & pdus.EXCEPTION_FLAG:
            self.stats["exceptions"] += 1
            self.stats[f"exception_{body[1]:02d}"] += 1  # every exception reply, whatever its cause
        out, late = with_crc(bytes([sid]) + body), 0
        if fault is not None and fault is not FaultKind.exception_reply:
            out, late = self.faults.damage(fault, out)
        if out is None:
            return None
        self.stats["replies"] += 1
        return Reply(out, self.turnaround_ns + late)

    def _execute(self, req: Pdu) -> bytes:
        """Run a decoded request against the drive: reply PDU (function code included)."""
        fc = req.function
        try:
            if fc in (3, 4):
                if not 1 <= req.count <= 125:
                    raise ModbusError(ILLEGAL_VALUE, f"read count {req.count} outside 1..125")
                return pdus.encode_response(fc, self.drive.read_registers(fc, req.address, req.count))
            if fc == 6:
                self.drive.write_registers(6, req.address, list(req.values))
                return pdus.encode_response(6, req.values, address=req.address)
            if not 1 <= req.count <= 123 or req.byte_count != 2 * req.count:
                raise ModbusError(ILLEGAL_VALUE, f"FC16 count {req.count}, byte count {req.byte_count}")
            self.drive.write_registers(16, req.address, list(req.values))
            return pdus.encode_response(16, address=req.address, count=req.count)
        except ModbusError as err:
            return pdus.encode_exception(fc, err.code)


def describe(frame: bytes, profile: Profile, request: bytes | None = None) -> str:
    """One line of human-readable meaning for a request (or, given its request, a reply)."""
    if len(frame) < 4:
        return f"{len(frame)} byte(s): too short for a frame"
    if not crc_ok(frame):
        return "bad CRC"
    sid, fc = frame[0], frame[1]
    head = f"id {sid} FC{fc & 0x7F}"

    def name(address: int) -> str:
        f = next((f for f in profile.fields if profile.base_address(f) == address), None)
        where = f"@{address:#06x} (S7 {(S7_INPUT_BASE if fc == 4 else S7_HOLDING_BASE) + address})"
        return f"{where} {f.name}{' [assumed]' if f.status == 'assumed' else ''}" if f else where

    if fc & pdus.EXCEPTION_FLAG:
        return f"{head} exception {frame[2]:02d}"
    if request is None:
        if fc in (3, 4) and len(frame) == 8:
            return f"{head} read {int.from_bytes(frame[4:6], 'big')} reg {name(int.from_bytes(frame[2:4], 'big'))}"
        if fc == 6 and len(frame) == 8:
            return f"{head} write {int.from_bytes(frame[4:6], 'big')} to {name(int.from_bytes(frame[2:4], 'big'))}"
        if fc == 16 and len(frame) >= 9:
            vals = [int.from_bytes(frame[7 + 2 * i: 9 + 2 * i], "big") for i in range(frame[6] // 2)]
            return f"{head} write {vals} to {name(int.from_bytes(frame[2:4], 'big'))}"
        return f"{head} ({len(frame)} bytes)"
    if fc in (3, 4):
        vals = [int.from_bytes(frame[3 + 2 * i: 5 + 2 * i], "big") for i in range(frame[2] // 2)]
        return f"{head} -> {vals}"
    return f"{head} -> ok"
