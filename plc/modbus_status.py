"""The STATUS words of `Modbus_Comm_Load` and `Modbus_Master`: the one table.

Codes and meanings as the S7-1200 system manual gives them for MB_COMM_LOAD and
MB_MASTER (SPEC §3). Every module that reports or tests a STATUS takes it from
here (`plc.modbus`, `plc.modbus_link`, the networks, the main job); the HMI's
texts (hmi/texts.yaml, ``Comm_Last_Status``) are checked against `TABLE` by a test.

The mapping of a slave's exception reply to a STATUS is the project's reading of
the manual (SPEC §3): 01 -> 16#8381, 02 -> 16#8383, 03 -> 16#8382, 04 and above
-> 16#8384 (`status_of_exception`).
"""
from __future__ import annotations

from dataclasses import dataclass

OK = 0x0000

# Modbus_Comm_Load, parameter errors
BAD_BAUD = 0x8181
BAD_PARITY = 0x8182

# Modbus_Master, parameter errors (the request ends in the same call)
BAD_STATION = 0x8186
BAD_MODE = 0x8188
BAD_DATA_ADDR = 0x8189
BAD_LENGTH = 0x818A
BAD_POINTER = 0x818C

# Modbus_Master, communication errors
NO_RESPONSE = 0x80C8
PORT_BUSY = 0x8200
CRC_ERROR = 0x8380
EXC_ILLEGAL_FUNCTION = 0x8381
EXC_ILLEGAL_VALUE = 0x8382
EXC_ILLEGAL_ADDRESS = 0x8383
EXC_OTHER = 0x8384
WRONG_FUNCTION = 0x8386
WRONG_SLAVE = 0x8387
ECHO_MISMATCH = 0x8388


@dataclass(frozen=True)
class StatusWord:
    """One STATUS word: its code, the block that reports it and what it means."""

    code: int
    block: str
    meaning: str

    @property
    def s7(self) -> str:
        return s7_hex(self.code)


TABLE: dict[int, StatusWord] = {w.code: w for w in (
    StatusWord(OK, "both", "no error"),
    StatusWord(BAD_BAUD, "Modbus_Comm_Load", "invalid baud rate"),
    StatusWord(BAD_PARITY, "Modbus_Comm_Load", "invalid parity"),
    StatusWord(BAD_STATION, "Modbus_Master", "invalid station address (MB_ADDR)"),
    StatusWord(BAD_MODE, "Modbus_Master", "invalid MODE, or a write to a read-only range"),
    StatusWord(BAD_DATA_ADDR, "Modbus_Master", "invalid data address (DATA_ADDR)"),
    StatusWord(BAD_LENGTH, "Modbus_Master", "invalid data length (DATA_LEN)"),
    StatusWord(BAD_POINTER, "Modbus_Master", "invalid DATA_PTR"),
    StatusWord(NO_RESPONSE, "Modbus_Master", "no response from the slave in time (after RETRIES)"),
    StatusWord(PORT_BUSY, "Modbus_Master", "the port is busy with another request"),
    StatusWord(CRC_ERROR, "Modbus_Master", "CRC error in the reply"),
    StatusWord(EXC_ILLEGAL_FUNCTION, "Modbus_Master", "function code not supported (exception 01)"),
    StatusWord(EXC_ILLEGAL_VALUE, "Modbus_Master", "data length or value refused (exception 03)"),
    StatusWord(EXC_ILLEGAL_ADDRESS, "Modbus_Master", "data address refused (exception 02)"),
    StatusWord(EXC_OTHER, "Modbus_Master", "the slave refused (exception 04 and above)"),
    StatusWord(WRONG_FUNCTION, "Modbus_Master", "the reply's function code does not match the request"),
    StatusWord(WRONG_SLAVE, "Modbus_Master", "the wrong slave answered"),
    StatusWord(ECHO_MISMATCH, "Modbus_Master", "the reply to a write does not echo it"),
)}
"""Every STATUS word the emulated blocks report, by code."""

_EXCEPTION_STATUS = {1: EXC_ILLEGAL_FUNCTION, 2: EXC_ILLEGAL_ADDRESS, 3: EXC_ILLEGAL_VALUE}

SLAVE_REFUSALS = frozenset({EXC_ILLEGAL_FUNCTION, EXC_ILLEGAL_VALUE, EXC_ILLEGAL_ADDRESS, EXC_OTHER})
"""The STATUS words of an exception reply (01, 02, 03, 04 and above): asking again will not help."""


def status_of_exception(code: int) -> int:
    """The STATUS word for a slave's exception `code`."""
    return _EXCEPTION_STATUS.get(code, EXC_OTHER)


def s7_hex(code: int) -> str:
    """A STATUS as the S7 writes it: 16#80C8."""
    return f"16#{code:04X}"


def describe(code: int) -> str:
    """``16#80C8 no response from the slave in time (after RETRIES)``; unknown codes say so."""
    word = TABLE.get(code)
    return f"{s7_hex(code)} {word.meaning if word else 'unknown STATUS'}"
