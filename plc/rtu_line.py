"""Modbus RTU on the serial line: the one line layer of the master and of the emulated drive.

Both ends use this module: the PLC's links (`plc.modbus_link`) and the emulated
drive (`drive_sim.rtu`, `drive_sim.slave`, `drive_sim.server`,
`drive_sim.pymodbus_engine`), so the two cannot disagree about the line. It holds:

- `LineFormat`: baud rate and character format (8 data bits; parity "N", "E" or
  "O"; 1 or 2 stop bits), the one representation. Other spellings (the S7
  PARITY input 0/1/2, a command line's letter) are turned into it at the edge
  by `parse_parity`, with a clear error for anything else.
- the character time and the t1.5 / t3.5 times (`LineFormat.char_ns`,
  `t15_ns`, `t35_ns`), the wire time of a transaction;
- CRC-16/MODBUS (`crc16`, `with_crc`, `crc_ok`);
- frame lengths (`request_length`, `reply_length`, `announced_length` of a reply,
  `announced_request_length` of a request);
- `sleep_until`, the absolute-deadline sleep both ends pace the line with.

Times ("MODBUS over Serial Line" V1.02 §2.5.1.1). A character is a start bit, 8
data bits, a parity bit or a second stop bit, and a stop bit: 11 bits in the
standard's formats (8E1, 8O1, 8N2); the common 8N1 has 10. t1.5 and t3.5 are 1.5
and 3.5 times the time of one character *of the line's format*; above 19200 Bd
they are fixed at 750 µs and 1750 µs. One formula and one rounding: the exact
rational value in ns, rounded down once (``35 * bits * 1e9 // (10 * baud)``),
never a rounded character time multiplied up. At 9600 Bd 8N1 that is
t3.5 = 3,645,833 ns (3.5 × 10 / 9600 s = 3,645,833.3 ns) and t1.5 = 1,562,500 ns;
at 9600 Bd 8E1 or 8N2, t3.5 = 4,010,416 ns. The character time itself,
`char_ns`, is rounded down the same way (1,041,666 ns at 9600 8N1), and a frame
of n bytes takes n · char_ns on the wire.

CRC-16/MODBUS: polynomial 0xA001 (0x8005 reflected), initial value 0xFFFF, no
final xor; `crc16` returns the textbook value (check value of "123456789" is
0x4B37), which goes on the wire low byte first.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

NS_PER_S = 1_000_000_000

MAX_ADU_BYTES = 256
"""Longest RTU frame: id + 253-byte PDU + 2 CRC bytes."""
MIN_ADU_BYTES = 4
"""Shortest RTU frame: id + function code + 2 CRC bytes."""

DATA_BITS = 8
"""RTU characters always carry 8 data bits."""

FIXED_ABOVE_BAUD = 19200
"""Above this baud rate t1.5 and t3.5 are fixed (`FIXED_T15_NS`, `FIXED_T35_NS`)."""
FIXED_T15_NS = 750_000
FIXED_T35_NS = 1_750_000

PARITIES = ("N", "E", "O")
"""The one representation of parity: none, even, odd."""

S7_PARITY = {0: "N", 1: "O", 2: "E"}
"""`Modbus_Comm_Load`'s PARITY input: 0 none, 1 odd, 2 even."""

Clock = Callable[[], int]


def parse_parity(value: object) -> str:
    """Parity as "N", "E" or "O", from those letters (any case) or the S7 PARITY number 0 / 1 / 2.

    The edge where configuration meets the line: anything else is a ValueError
    that names what is accepted.
    """
    if isinstance(value, str) and value.strip().upper() in PARITIES:
        return value.strip().upper()
    if isinstance(value, int) and not isinstance(value, bool) and value in S7_PARITY:
        return S7_PARITY[value]
    raise ValueError(f"parity must be N, E or O (or the S7 PARITY number 0 none, 1 odd, 2 even), got {value!r}")


@dataclass(frozen=True)
class LineFormat:
    """Baud rate and character format of an RTU line; its character, t1.5 and t3.5 times."""

    baud: int = 9600
    parity: str = "N"
    """N, E or O; see `parse_parity` for other spellings."""
    stop_bits: int = 1
    """The thesis's "no parity" is 8N1 in practice; the standard's no-parity format is 8N2."""
    data_bits: int = DATA_BITS

    def __post_init__(self) -> None:
        if isinstance(self.baud, bool) or not isinstance(self.baud, int) or self.baud <= 0:
            raise ValueError(f"baud must be a positive integer, got {self.baud!r}")
        if self.parity not in PARITIES:
            raise ValueError(f"parity must be N, E or O, got {self.parity!r} (parse_parity converts 0/1/2)")
        if self.stop_bits not in (1, 2):
            raise ValueError(f"stop bits must be 1 or 2, got {self.stop_bits!r}")
        if self.data_bits != DATA_BITS:
            raise ValueError(f"Modbus RTU uses 8 data bits, got {self.data_bits!r}")

    @property
    def char_bits(self) -> int:
        """Start + 8 data + parity (if any) + stop bits: 10 for 8N1, 11 for 8E1, 8O1 and 8N2."""
        return 1 + self.data_bits + (self.parity != "N") + self.stop_bits

    def _chars_ns(self, tenths: int) -> int:
        """`tenths`/10 character times [ns], rounded down once."""
        return tenths * self.char_bits * NS_PER_S // (10 * self.baud)

    @property
    def char_ns(self) -> int:
        """Time one character occupies on the wire [ns]."""
        return self._chars_ns(10)

    @property
    def t15_ns(self) -> int:
        """Longest idle gap allowed between two characters of one frame [ns]."""
        return FIXED_T15_NS if self.baud > FIXED_ABOVE_BAUD else self._chars_ns(15)

    @property
    def t35_ns(self) -> int:
        """Shortest silence that separates frames [ns]."""
        return FIXED_T35_NS if self.baud > FIXED_ABOVE_BAUD else self._chars_ns(35)

    def wire_ns(self, nbytes: int) -> int:
        """Time `nbytes` characters take on the wire, back to back [ns]."""
        return nbytes * self.char_ns

    def transaction_ns(self, request_bytes: int, reply_bytes: int, turnaround_ns: int = 0) -> int:
        """One request/reply cycle [ns]: request, max(t3.5, turnaround), reply, t3.5."""
        return self.wire_ns(request_bytes + reply_bytes) + max(self.t35_ns, turnaround_ns) + self.t35_ns

    def wire_limit_tx_per_s(self, request_bytes: int, reply_bytes: int) -> float:
        """Most transactions per second the line can carry with zero turnaround."""
        return NS_PER_S / self.transaction_ns(request_bytes, reply_bytes)

    def serial_kwargs(self) -> dict:
        """The format as pyserial's keyword arguments (``serial.Serial(port, **line.serial_kwargs())``)."""
        return {"baudrate": self.baud, "bytesize": self.data_bits, "parity": self.parity, "stopbits": self.stop_bits}


def _crc_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = (crc >> 1) ^ 0xA001 if crc & 1 else crc >> 1
        table.append(crc)
    return tuple(table)


_CRC_TABLE = _crc_table()


def crc16(data: bytes) -> int:
    """CRC-16/MODBUS of `data` as an integer (textbook value: "123456789" gives 0x4B37)."""
    crc = 0xFFFF
    for byte in data:
        crc = (crc >> 8) ^ _CRC_TABLE[(crc ^ byte) & 0xFF]
    return crc


def with_crc(body: bytes) -> bytes:
    """`body` (id + PDU) followed by its CRC, low byte first as RTU sends it."""
    return bytes(body) + crc16(body).to_bytes(2, "little")


def crc_ok(frame: bytes) -> bool:
    """True when the last two bytes of `frame` are the CRC of the rest."""
    return len(frame) >= 3 and crc16(frame[:-2]) == int.from_bytes(frame[-2:], "little")


def request_length(function: int, count: int) -> int | None:
    """Bytes of the request frame for FC1-6 (`count` ignored for FC5/6), FC15 and FC16; None for others."""
    if function in (1, 2, 3, 4, 5, 6):
        return 8
    if function == 15:
        return 9 + (count + 7) // 8
    if function == 16:
        return 9 + 2 * count
    return None


def reply_length(function: int, count: int) -> int | None:
    """Bytes of the normal reply frame to a request for `count` bits or registers; None for other codes.

    FC1/2: 5 + ceil(count / 8); FC3/4: 5 + 2 · count; FC5/6/15/16 (an echo): 8.
    An exception reply is always `EXCEPTION_REPLY_LENGTH` bytes.
    """
    if function in (1, 2):
        return 5 + (count + 7) // 8
    if function in (3, 4):
        return 5 + 2 * count
    if function in (5, 6, 15, 16):
        return 8
    return None


EXCEPTION_REPLY_LENGTH = 5
"""id, function code | 0x80, exception code, CRC."""


def announced_length(head: bytes) -> int | None:
    """The length of the reply frame that starts with `head`, as far as its first 3 bytes tell.

    None while fewer than 3 bytes are in, or for a function code whose reply
    length this layer does not know.
    """
    if len(head) < 3:
        return None
    function = head[1]
    if function & 0x80:
        return EXCEPTION_REPLY_LENGTH
    if function in (5, 6, 15, 16):
        return 8
    if function in (1, 2, 3, 4):
        return 5 + head[2]
    return None


_FIXED_REQUEST_LENGTH = {1: 8, 2: 8, 3: 8, 4: 8, 5: 8, 6: 8, 7: 4, 8: 8, 11: 4, 12: 4, 17: 4, 22: 10, 24: 6}
"""Request frames of fixed length, by function code (FC8: the usual 2 data bytes of a diagnostic)."""
_COUNTED_REQUEST_LENGTH = {15: (6, 9), 16: (6, 9), 20: (2, 5), 21: (2, 5), 23: (10, 13)}
"""Request frames that carry a byte count: function code -> (index of the count, length without the counted bytes)."""


def request_head_length(function: int) -> int | None:
    """How many leading bytes of a request with this function code tell its length; None for codes this layer does not know.

    2 (id and function code) for fixed-length requests; up to and including the byte
    count for FC15, 16, 20, 21 and 23.
    """
    if function in _FIXED_REQUEST_LENGTH:
        return 2
    if function in _COUNTED_REQUEST_LENGTH:
        return _COUNTED_REQUEST_LENGTH[function][0] + 1
    return None


def announced_request_length(head: bytes) -> int | None:
    """The length of the request frame that starts with `head`, as far as its bytes tell.

    What a slave needs when gaps cannot delimit frames (behind a USB adapter): FC1-6
    are 8 bytes, FC16 9 + its byte count, and so on. None while fewer than
    `request_head_length` bytes are in, or for a function code this layer does not know.
    The byte count is taken as sent; whether it fits the quantity is the slave's to check.
    """
    if len(head) < 2 or (need := request_head_length(head[1])) is None or len(head) < need:
        return None
    if head[1] in _FIXED_REQUEST_LENGTH:
        return _FIXED_REQUEST_LENGTH[head[1]]
    at, base = _COUNTED_REQUEST_LENGTH[head[1]]
    return base + head[at]


def sleep_until(deadline_ns: int, clock: Clock = time.monotonic_ns) -> None:
    """Sleep to an absolute deadline of `clock` [ns] (deadlines, not durations, so that jitter does not add up)."""
    while (left := deadline_ns - clock()) > 0:
        time.sleep(left / 1e9)
