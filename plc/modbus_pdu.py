"""Modbus PDUs as bytes, for the function codes this project speaks: the one codec of both ends.

Why the project owns this: pymodbus, our Modbus stack, has no documented public
API for the bytes of a PDU or for taking an RTU frame apart. Its PDU classes'
``encode``/``decode`` are internals, and the patch release 3.16.3 renamed them
(``x_encode``/``x_decode``), which stopped `camdrum run` in its second scan. What we
need is small and fixed by the standard (MODBUS Application Protocol V1.1b3 §6,
exceptions §7), so it lives here, tested against independent peers (modbus-tk,
minimalmodbus), and pymodbus is used only through its public client and server.

Function codes: 1 read coils, 2 read discrete inputs, 3 read holding registers,
4 read input registers, 5 write single coil, 6 write single register,
15 write multiple coils, 16 write multiple registers; and exception replies
(function code | 0x80, one exception code byte).

A PDU here is the function code followed by its data, without the slave id and
the CRC (those are the line's: `plc.rtu_line.with_crc`). Addresses are the
0-based PDU addresses; the S7 40001 convention is `plc.modbus`'s business.
Values are registers (0..0xFFFF) or bits as 0/1.

Decoding checks that the bytes have exactly the length their function code
(and byte count) gives; anything else raises `PduError`. A request decoder does
not judge quantities (a count of 0, a byte count that does not match the count):
the standard answers those with exception 03, which is the slave's business.
"""
from __future__ import annotations

from dataclasses import dataclass

READ_COILS, READ_DISCRETE_INPUTS, READ_HOLDING_REGISTERS, READ_INPUT_REGISTERS = 1, 2, 3, 4
WRITE_SINGLE_COIL, WRITE_SINGLE_REGISTER, WRITE_MULTIPLE_COILS, WRITE_MULTIPLE_REGISTERS = 5, 6, 15, 16

FUNCTIONS = (1, 2, 3, 4, 5, 6, 15, 16)
"""The function codes this codec knows."""
BIT_READS, REGISTER_READS = (1, 2), (3, 4)

EXCEPTION_FLAG = 0x80
"""Set in the function code of an exception reply."""

ILLEGAL_FUNCTION, ILLEGAL_DATA_ADDRESS, ILLEGAL_DATA_VALUE = 1, 2, 3
SERVER_DEVICE_FAILURE, ACKNOWLEDGE, SERVER_DEVICE_BUSY = 4, 5, 6

COIL_ON, COIL_OFF = 0xFF00, 0x0000
"""FC5's value field."""


class PduError(ValueError):
    """The bytes do not fit their function code (length, byte count), or the function code is not known."""


@dataclass(frozen=True)
class Pdu:
    """A decoded request or reply.

    - read requests: `address`, `count`;
    - FC5/FC6 (request and echo): `address`, `values` = (the 16-bit value field,);
      for FC5 that is 0xFF00 (on) or 0x0000 (off) as sent;
    - FC15/FC16 requests: `address`, `count`, `byte_count`, `values` (bits or registers);
    - read replies: `byte_count`, `values` (bits: every bit of the data bytes, 8 per byte);
    - FC15/FC16 echoes: `address`, `count`;
    - exception replies: `function` without the 0x80 flag, `exception`.
    """

    function: int
    address: int = 0
    count: int = 0
    values: tuple[int, ...] = ()
    byte_count: int | None = None
    exception: int | None = None

    @property
    def is_exception(self) -> bool:
        return self.exception is not None


def _word(value: int) -> bytes:
    return (value & 0xFFFF).to_bytes(2, "big")


def _words(data: bytes) -> tuple[int, ...]:
    return tuple(int.from_bytes(data[i:i + 2], "big") for i in range(0, len(data) - 1, 2))


def pack_bits(bits) -> bytes:
    """Bits (truthy / falsy) into bytes, the first bit in the least significant bit of the first byte."""
    bits = [bool(b) for b in bits]
    return bytes(sum(1 << k for k, b in enumerate(bits[i:i + 8]) if b) for i in range(0, len(bits), 8))


def unpack_bits(data: bytes) -> tuple[int, ...]:
    """Every bit of `data` as 0/1, least significant bit of each byte first."""
    return tuple((byte >> k) & 1 for byte in data for k in range(8))


def _function(function: int) -> int:
    if function not in FUNCTIONS:
        raise PduError(f"function code {function} is not one this codec knows ({FUNCTIONS})")
    return function


def _check_address(address: int) -> None:
    if not 0 <= address <= 0xFFFF:
        raise ValueError(f"address {address} outside 0..65535")


def encode_request(function: int, address: int, count: int = 0, values=()) -> bytes:
    """The request PDU: FC1-4 read `count` from `address`; FC5/6 write `values[0]`; FC15/16 write `values`.

    FC5 sends 0xFF00 for a true value, 0x0000 for a false one; registers are taken modulo 2**16.
    """
    _function(function)
    _check_address(address)
    head = bytes([function]) + address.to_bytes(2, "big")
    if function in BIT_READS + REGISTER_READS:
        return head + _word(count)
    if function == WRITE_SINGLE_COIL:
        return head + _word(COIL_ON if values[0] else COIL_OFF)
    if function == WRITE_SINGLE_REGISTER:
        return head + _word(values[0])
    data = pack_bits(values) if function == WRITE_MULTIPLE_COILS else b"".join(_word(v) for v in values)
    return head + _word(len(values)) + bytes([len(data)]) + data


def decode_request(pdu: bytes) -> Pdu:
    """A request PDU taken apart; `PduError` if its length does not fit its function code."""
    if not pdu:
        raise PduError("empty PDU")
    function, body = _function(pdu[0]), pdu[1:]
    if function in (1, 2, 3, 4, 5, 6):
        if len(body) != 4:
            raise PduError(f"FC{function} request needs 4 data bytes, got {len(body)}")
        address, field = int.from_bytes(body[:2], "big"), int.from_bytes(body[2:], "big")
        if function in (5, 6):
            return Pdu(function, address, 1, (field,))
        return Pdu(function, address, field)
    if len(body) < 5 or len(body) != 5 + body[4]:
        raise PduError(f"FC{function} byte count does not match the PDU length {len(pdu)}")
    address, count, byte_count, data = int.from_bytes(body[:2], "big"), int.from_bytes(body[2:4], "big"), body[4], body[5:]
    values = unpack_bits(data)[:count] if function == WRITE_MULTIPLE_COILS else _words(data)
    return Pdu(function, address, count, values, byte_count)


def encode_response(function: int, values=(), address: int = 0, count: int = 0) -> bytes:
    """The normal reply PDU: FC1-4 carry `values`; FC5/6 echo `address` and `values[0]`; FC15/16 `address`, `count`.

    For FC5, `values[0]` is the value field as the request sent it (0xFF00 / 0x0000).
    """
    _function(function)
    if function in BIT_READS:
        data = pack_bits(values)
        return bytes([function, len(data)]) + data
    if function in REGISTER_READS:
        data = b"".join(_word(v) for v in values)
        return bytes([function, len(data)]) + data
    _check_address(address)
    if function in (5, 6):
        return bytes([function]) + address.to_bytes(2, "big") + _word(values[0])
    return bytes([function]) + address.to_bytes(2, "big") + _word(count)


def encode_exception(function: int, code: int) -> bytes:
    """The exception reply PDU to a request with `function`."""
    return bytes([(function | EXCEPTION_FLAG) & 0xFF, code & 0xFF])


def decode_response(pdu: bytes) -> Pdu:
    """A reply PDU (normal or exception) taken apart; `PduError` if its length does not fit."""
    if not pdu:
        raise PduError("empty PDU")
    if pdu[0] & EXCEPTION_FLAG:
        if len(pdu) != 2:
            raise PduError(f"an exception reply has 2 PDU bytes, got {len(pdu)}")
        return Pdu(pdu[0] & 0x7F, exception=pdu[1])
    function, body = _function(pdu[0]), pdu[1:]
    if function in BIT_READS + REGISTER_READS:
        if not body or len(body) != 1 + body[0]:
            raise PduError(f"FC{function} byte count does not match the PDU length {len(pdu)}")
        if function in REGISTER_READS and body[0] % 2:
            raise PduError(f"FC{function} byte count {body[0]} is odd")
        data = body[1:]
        return Pdu(function, values=unpack_bits(data) if function in BIT_READS else _words(data), byte_count=body[0])
    if len(body) != 4:
        raise PduError(f"FC{function} reply needs 4 data bytes, got {len(body)}")
    address, field = int.from_bytes(body[:2], "big"), int.from_bytes(body[2:], "big")
    if function in (5, 6):
        return Pdu(function, address, 1, (field,))
    return Pdu(function, address, field)
