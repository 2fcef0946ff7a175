"""The drive's side of the RTU line: request frames as a master sends them (tests, the bench, the figures).

The line itself (character format, t1.5 / t3.5, CRC-16/MODBUS, frame lengths) is
`plc.rtu_line`, the one line layer the PLC's master uses too, and the PDUs are
`plc.modbus_pdu`'s; this module only builds the requests.
"""
from __future__ import annotations

from plc import modbus_pdu
from plc.rtu_line import with_crc


def read_request(slave_id: int, address: int, count: int, function: int = 3) -> bytes:
    """An FC3/FC4 request frame with CRC (`address` 0-based PDU address)."""
    return with_crc(bytes([slave_id]) + modbus_pdu.encode_request(function, address, count))


def write_single_request(slave_id: int, address: int, value: int) -> bytes:
    """An FC6 request frame with CRC."""
    return with_crc(bytes([slave_id]) + modbus_pdu.encode_request(6, address, values=(value,)))


def write_multiple_request(slave_id: int, address: int, values: list[int]) -> bytes:
    """An FC16 request frame with CRC."""
    return with_crc(bytes([slave_id]) + modbus_pdu.encode_request(16, address, values=values))
