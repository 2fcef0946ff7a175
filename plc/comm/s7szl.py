"""The system status lists (SZL) an S7-1200 answers, and the user-data PDUs that carry them.

A "read SZL" is a user-data job (ROSCTR 7, function group 4, subfunction 1) asking
for one partial list by ID and index. The reply's data is the list: SZL-ID, index,
LENTHDR (bytes per record), N_DR (records), then the records. Layouts are those of the
S7 system manual ("System Software for S7-300/400, System and Standard Functions",
SZL chapter), which Wireshark's s7comm dissector decodes field by field; the values
are the S7-1200's where public records of real CPUs give them (docs/comm.md names
them). A list longer than one PDU is sent in fragments, as a CPU does: each reply
says whether more follow, and the client asks for the next one.

Pure functions over bytes, so they are tested without a socket.
"""
from __future__ import annotations

import struct
import time
from dataclasses import dataclass

USERDATA = 0x07
GROUP_CPU, READ_SZL = 0x04, 0x01
REQUEST, RESPONSE = 0x4, 0x8
OK, NO_DATA = 0xFF, 0x0A
"""Data return codes: success, and "object does not exist" (also the empty form of a follow-up)."""
OCTETS = 0x09
SZL_NOT_AVAILABLE = 0xD401    # "information function unavailable": no such SZL-ID
INDEX_NOT_AVAILABLE = 0xD402  # an SZL-ID the CPU has, but not with that index
NOT_IMPLEMENTED = 0x8104      # "this service is not implemented on the module"

MODULE_TYPE = "CPU 1214C DC/DC/DC"
ORDER_NUMBER, FIRMWARE = "6ES7 214-1AG40-0XB0", (4, 4, 0)
"""The bench's CPU class (SPEC §1), with the firmware that brought the OPC UA server."""
HARDWARE_VERSION = 1
STATION = "S71200/ET200MP station_1"
"""TIA Portal's default station name for a 1200, as real CPUs report it."""
SERIAL = "S C-CAMDRUM-SOFT"
"""No hardware serial: a value that says what answers."""
COPYRIGHT = "Original Siemens Equipment"
PDU_SIZE = 240
CONNECTIONS = 16
"""The S7-1200's connections for PG, HMI and S7 partners together; the 17th is closed."""
SIEMENS_VENDOR, PROFILE, PROFILE_TYPE = 0x002A, 0xF600, 0x0001
"""SZL 16#001C index 9: the PROFINET vendor ID of Siemens, the "generic device" profile."""

MODE_CODE = {"STOP": 0x4, "STARTUP": 0x5, "RUN": 0x8}
"""SZL 16#0424 mode codes: STOP (internal), STARTUP (complete restart), RUN."""
EVENT = {"STOP": 0x4304, "STARTUP": 0x4301, "RUN": 0x4302}
"""The diagnostic event of the last mode transition: to STOP, STOP to STARTUP, STARTUP to RUN."""
LED_SF, LED_RUN, LED_STOP, LED_MAINT = 0x0001, 0x0004, 0x0005, 0x0015
"""The 1200's front LEDs as SZL 16#0019 names them: ERROR (SF), RUN/STOP (two colours), MAINT."""


@dataclass(frozen=True)
class CPUStatus:
    """What the status lists say of the CPU now: its mode, the previous one, when it changed (Unix s)."""

    mode: str
    previous: str
    since_s: float


@dataclass(frozen=True)
class UserData:
    """A user-data job's parameters: type (4 request), function group, subfunction, sequence, data."""

    ref: int
    kind: int
    group: int
    subfunction: int
    sequence: int
    data_unit: int
    return_code: int
    data: bytes


class BadUserData(ValueError):
    """A user-data PDU this module cannot parse."""


def parse_userdata(pdu: bytes) -> UserData:
    if len(pdu) < 18 or pdu[0] != 0x32 or pdu[1] != USERDATA:
        raise BadUserData("not a user-data PDU")
    ref, plen, dlen = struct.unpack_from(">HHH", pdu, 4)
    if len(pdu) != 10 + plen + dlen or plen < 8 or pdu[12] != 0x12 or pdu[13] + 4 != plen:
        raise BadUserData("header lengths do not match the PDU")
    kind_group, subfunction, sequence = pdu[15], pdu[16], pdu[17]
    data_unit = pdu[18] if plen >= 12 else 0
    data = pdu[10 + plen:]
    if len(data) < 4:
        raise BadUserData("data part shorter than its header")
    length = struct.unpack_from(">H", data, 2)[0]
    return UserData(ref, kind_group >> 4, kind_group & 0x0F, subfunction, sequence, data_unit, data[0],
                    data[4:4 + length])


def reply(job: UserData, data: bytes, sequence: int = 0, more: bool = False, error: int = 0) -> bytes:
    """The response to `job`: its group and subfunction echoed, `data` with return code OK (or the
    empty "no data" form with `error` in the parameters); `more` says another fragment follows."""
    params = struct.pack(">BBBBBBBBBBH", 0x00, 0x01, 0x12, 0x08, 0x12, RESPONSE << 4 | job.group,
                         job.subfunction, sequence, sequence, 1 if more else 0, error)
    body = struct.pack(">BBH", OK, OCTETS, len(data)) + data if not error else struct.pack(">BBH", NO_DATA, 0, 0)
    return struct.pack(">BBHHHH", 0x32, USERDATA, 0, job.ref, len(params), len(body)) + params + body


def error_reply(job: UserData, error: int) -> bytes:
    return reply(job, b"", error=error)


def fragments(data: bytes, pdu_size: int) -> list[bytes]:
    """`data` cut to what fits one reply PDU (header 10, parameters 12, data header 4)."""
    room = max(pdu_size - 26, 2)
    return [data[k:k + room] for k in range(0, len(data), room)] or [b""]


# -- the lists -----------------------------------------------------------------------------

def _text(text: str, size: int) -> bytes:
    return text.encode("ascii", "replace")[:size].ljust(size, b"\x00")


def _module_records() -> dict[int, bytes]:
    """SZL 16#0011 records, 28 bytes each: index, MlfB (20), BGTyp, Ausbg, Ausbe."""
    mlfb = ORDER_NUMBER.ljust(20).encode()           # real CPUs pad the order number with a space
    major, minor, patch = FIRMWARE
    return {
        0x0001: struct.pack(">H20sHHH", 0x0001, mlfb, 0x0000, 0x0000, HARDWARE_VERSION),  # the module
        0x0006: struct.pack(">H20sHHH", 0x0006, mlfb, 0x0000, 0x0000, HARDWARE_VERSION),  # basic hardware
        0x0007: struct.pack(">H20sHBBBB", 0x0007, b" " * 20, 0x0000, ord("V"), major, minor, patch),  # firmware
    }


def _component_records(name: str) -> dict[int, bytes]:
    """SZL 16#001C records, 34 bytes each: index, then 32 bytes of text or numbers."""
    texts = {0x0001: (STATION, 24), 0x0002: (name, 24), 0x0003: ("", 32), 0x0004: (COPYRIGHT, 26),
             0x0005: (SERIAL, 24), 0x0007: (MODULE_TYPE, 32), 0x0008: ("", 32), 0x000B: ("", 32)}
    records = {k: struct.pack(">H", k) + _text(t, size).ljust(32, b"\x00") for k, (t, size) in texts.items()}
    records[0x0009] = struct.pack(">HHHH", 0x0009, SIEMENS_VENDOR, PROFILE, PROFILE_TYPE).ljust(34, b"\x00")
    return dict(sorted(records.items()))


def _communication_record() -> bytes:
    """SZL 16#0131 index 1, 40 bytes: index, PDU size, connections, MPI and bus rates (none), reserved."""
    return struct.pack(">HHHII", 0x0001, PDU_SIZE, CONNECTIONS, 0, 0).ljust(40, b"\x00")


def _protection_record() -> bytes:
    """SZL 16#0232 index 4, 40 bytes: protection level of the (absent) mode selector, of the
    parameters, the one in force, the selector position (0: the 1200 has none), the startup switch."""
    return struct.pack(">HHHHHH", 0x0004, 1, 1, 1, 0, 0).ljust(40, b"\x00")


def _bcd(value: int) -> int:
    return (value // 10) << 4 | value % 10


def _timestamp(unix_s: float) -> bytes:
    """S7 DATE_AND_TIME: BCD year, month, day, hour, minute, second, ms (3 digits), weekday (1 Sunday)."""
    t = time.localtime(unix_s)
    ms = int(unix_s * 1000) % 1000
    weekday = (t.tm_wday + 1) % 7 + 1
    return bytes([_bcd(t.tm_year % 100), _bcd(t.tm_mon), _bcd(t.tm_mday), _bcd(t.tm_hour), _bcd(t.tm_min),
                  _bcd(t.tm_sec), _bcd(ms // 10), (ms % 10) << 4 | weekday])


def _mode_record(status: CPUStatus) -> bytes:
    """SZL 16#0424, 20 bytes: event ID, 16#FF, previous and requested mode, reserved, startup info, time."""
    modes = MODE_CODE[status.previous] << 4 | MODE_CODE[status.mode]
    return struct.pack(">HBBIBBBB", EVENT[status.mode], 0xFF, modes, 0, 0, 0, 0, 0) + _timestamp(status.since_s)


def _led_records(status: CPUStatus) -> list[bytes]:
    """SZL 16#0019, 4 bytes each: LED ID, on, flashing. STARTUP flashes the RUN/STOP LED."""
    run, stop = status.mode == "RUN", status.mode == "STOP"
    starting = status.mode == "STARTUP"
    return [struct.pack(">HBB", LED_SF, 0, 0), struct.pack(">HBB", LED_RUN, run or starting, 1 if starting else 0),
            struct.pack(">HBB", LED_STOP, stop, 0), struct.pack(">HBB", LED_MAINT, 0, 0)]


SUPPORTED = (0x0000, 0x0011, 0x0111, 0x001C, 0x011C, 0x0019, 0x0131, 0x0232, 0x0424)
"""The SZL-IDs this CPU answers (also as 16#0Fxx, header only), listed by SZL 16#0000."""


def szl(szl_id: int, index: int, status: CPUStatus, name: str) -> bytes | int:
    """The partial list (SZL-ID, index, LENTHDR, N_DR, records), or the error code when there is none."""
    header_only = szl_id & 0x0F00 == 0x0F00
    base = szl_id & 0xF0FF if header_only else szl_id
    found = _records(base, index, status, name)
    if isinstance(found, int):
        return found
    size, records = found
    body = b"" if header_only else b"".join(records)
    return struct.pack(">HHHH", szl_id, index, size, len(records)) + body


def _records(szl_id: int, index: int, status: CPUStatus, name: str) -> tuple[int, list[bytes]] | int:
    if szl_id == 0x0000:
        return 2, [struct.pack(">H", i) for i in SUPPORTED]
    if szl_id in (0x0011, 0x0111):
        modules = _module_records()
        if szl_id == 0x0011:
            return 28, list(modules.values())
        return (28, [modules[index]]) if index in modules else INDEX_NOT_AVAILABLE
    if szl_id in (0x001C, 0x011C):
        components = _component_records(name)
        if szl_id == 0x001C:
            return 34, list(components.values())
        return (34, [components[index]]) if index in components else INDEX_NOT_AVAILABLE
    if szl_id == 0x0019:
        return 4, _led_records(status)
    if szl_id == 0x0131:
        return (40, [_communication_record()]) if index == 0x0001 else INDEX_NOT_AVAILABLE
    if szl_id == 0x0232:
        return (40, [_protection_record()]) if index == 0x0004 else INDEX_NOT_AVAILABLE
    if szl_id == 0x0424:
        return 20, [_mode_record(status)]
    return SZL_NOT_AVAILABLE
