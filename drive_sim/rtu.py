"""Modbus RTU on the serial line: CRC, character format and the t1.5 / t3.5 times.

The numbers follow "MODBUS over Serial Line" V1.02 §2.5: a character is a start
bit, 8 data bits, a parity bit or a second stop bit, and a stop bit (11 bits);
8N1 (10 bits) is the common practical exception. Above 19200 Bd the inter-
character and inter-frame times are fixed at 0.75 ms and 1.75 ms.
"""
from __future__ import annotations

from dataclasses import dataclass

from pymodbus.framer.rtu import FramerRTU

NS_PER_S = 1_000_000_000

MAX_ADU_BYTES = 256
"""Longest RTU frame: id + 253-byte PDU + 2 CRC bytes."""


def crc16(data: bytes) -> int:
    """CRC-16/MODBUS of `data` (poly 0xA001 reflected, init 0xFFFF), as an integer.

    pymodbus's `FramerRTU.compute_CRC` returns the two CRC bytes in wire order packed
    big-endian; swapping them back gives the textbook value (check "123456789" -> 0x4B37).
    """
    wire = FramerRTU.compute_CRC(data)
    return ((wire & 0xFF) << 8) | (wire >> 8)


def with_crc(body: bytes) -> bytes:
    """`body` (id + PDU) followed by its CRC, low byte first as RTU sends it."""
    return body + crc16(body).to_bytes(2, "little")


def crc_ok(frame: bytes) -> bool:
    """True when the last two bytes of `frame` are the CRC of the rest."""
    return len(frame) >= 3 and crc16(frame[:-2]) == int.from_bytes(frame[-2:], "little")


@dataclass(frozen=True)
class LineFormat:
    """Baud rate and character format of the serial line."""

    baud: int = 9600
    parity: str = "N"
    """N, E or O."""
    stopbits: int = 1

    def __post_init__(self) -> None:
        if self.baud <= 0:
            raise ValueError(f"baud must be positive, got {self.baud}")
        if self.parity not in ("N", "E", "O"):
            raise ValueError(f"parity must be N, E or O, got {self.parity!r}")
        if self.stopbits not in (1, 2):
            raise ValueError(f"stopbits must be 1 or 2, got {self.stopbits}")

    @property
    def bits_per_char(self) -> int:
        """Start + 8 data + parity (if any) + stop bits: 10 for 8N1, 11 for 8E1/8N2."""
        return 1 + 8 + (0 if self.parity == "N" else 1) + self.stopbits

    @property
    def char_ns(self) -> int:
        """Time one character occupies on the wire [ns]."""
        return self.bits_per_char * NS_PER_S // self.baud

    @property
    def t15_ns(self) -> int:
        """Longest gap allowed between characters of one frame [ns]."""
        return 750_000 if self.baud > 19200 else 3 * self.char_ns // 2

    @property
    def t35_ns(self) -> int:
        """Shortest silence that separates frames [ns]."""
        return 1_750_000 if self.baud > 19200 else 7 * self.char_ns // 2

    def wire_ns(self, nbytes: int) -> int:
        """Time `nbytes` characters take on the wire, back to back [ns]."""
        return nbytes * self.char_ns

    def transaction_ns(self, request_bytes: int, reply_bytes: int, turnaround_ns: int = 0) -> int:
        """One request/reply cycle: both frames, each followed by t3.5 of silence [ns].

        The slave's wait before replying is max(t3.5, turnaround).
        """
        return (
            self.wire_ns(request_bytes + reply_bytes)
            + max(self.t35_ns, turnaround_ns)
            + self.t35_ns
        )

    def wire_limit_tx_per_s(self, request_bytes: int, reply_bytes: int) -> float:
        """Most transactions per second the line can carry with zero turnaround."""
        return NS_PER_S / self.transaction_ns(request_bytes, reply_bytes)


def read_request(slave_id: int, address: int, count: int, function: int = 3) -> bytes:
    """An FC3/FC4 request frame with CRC (`address` 0-based PDU address)."""
    return with_crc(bytes([slave_id, function]) + address.to_bytes(2, "big") + count.to_bytes(2, "big"))


def write_single_request(slave_id: int, address: int, value: int) -> bytes:
    """An FC6 request frame with CRC."""
    return with_crc(bytes([slave_id, 6]) + address.to_bytes(2, "big") + (value & 0xFFFF).to_bytes(2, "big"))


def write_multiple_request(slave_id: int, address: int, values: list[int]) -> bytes:
    """An FC16 request frame with CRC."""
    data = b"".join((v & 0xFFFF).to_bytes(2, "big") for v in values)
    return with_crc(
        bytes([slave_id, 16]) + address.to_bytes(2, "big") + len(values).to_bytes(2, "big")
        + bytes([len(data)]) + data
    )


def reply_length(request: bytes) -> int | None:
    """Length of the normal reply to a well-formed FC3/4/6/16 request; None for others."""
    function = request[1]
    if function in (3, 4):
        return 5 + 2 * int.from_bytes(request[4:6], "big")
    if function in (6, 16):
        return 8
    return None
