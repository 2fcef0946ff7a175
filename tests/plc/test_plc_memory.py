import struct

import pytest
from hypothesis import given, settings, strategies as st

from plc.errors import AddressError, RangeError
from plc.memory import TYPES, Memory, parse_address

SETTINGS = settings(max_examples=60, deadline=None)


@pytest.mark.parametrize("text, area, byte, width, bit, db", [
    ("%I0.0", "I", 0, "X", 0, None), ("%IW64", "I", 64, "W", None, None),
    ("%ID1000", "I", 1000, "D", None, None), ("%Q0.1", "Q", 0, "X", 1, None),
    ("%M10.3", "M", 10, "X", 3, None), ("%MW20", "M", 20, "W", None, None),
    ("%MD24", "M", 24, "D", None, None), ("%MB7", "M", 7, "B", None, None),
    ("%DB5.DBX0.0", "DB", 0, "X", 0, 5), ("%DB5.DBW2", "DB", 2, "W", None, 5),
    ("%DB5.DBD4", "DB", 4, "D", None, 5), ("mw20", "M", 20, "W", None, None),
])
def test_parse_address(text, area, byte, width, bit, db):
    a = parse_address(text)
    assert (a.area, a.byte, a.width, a.bit, a.db) == (area, byte, width, bit, db)
    assert parse_address(str(a)) == a


@pytest.mark.parametrize("text", ["%M10.8", "%X1", "%MW", "%DB0.DBW2", "M10", "%I1.2.3", ""])
def test_bad_addresses_are_refused(text):
    with pytest.raises(AddressError):
        parse_address(text)


def test_big_endian_overlap():
    m = Memory()
    m.write("%MW10", 0x1234)
    assert (m.read("%MB10"), m.read("%MB11")) == (0x12, 0x34)
    m.write("%MD10", 0, "DInt")
    m.write("%M10.0", True)
    assert m.read("%MB10") == 1 and m.read("%MW10") == 0x0100
    m.write("%MD20", -2.5, "Real")
    assert m.areas["M"][20:24] == struct.pack(">f", -2.5)


@pytest.mark.parametrize("type_name, address, bad", [
    ("Int", "%MW0", 32768), ("Int", "%MW0", -32769), ("Word", "%MW0", -1),
    ("Byte", "%MB0", 256), ("DInt", "%MD0", 2**31), ("Bool", "%M0.0", 2),
    ("Int", "%MW0", 1.5), ("Real", "%MD0", 1e39), ("Time", "%MD0", "5s"),
])
def test_writes_are_range_checked(type_name, address, bad):
    m = Memory()
    with pytest.raises(RangeError):
        m.write(address, bad, type_name)
    assert not any(m.areas["M"][:4])


def test_address_outside_area_and_wrong_width():
    m = Memory(data_blocks={5: 4})
    with pytest.raises(AddressError):
        m.read("%MW8191")
    with pytest.raises(AddressError):
        m.read("%DB5.DBD2")
    with pytest.raises(AddressError):
        m.read("%DB6.DBW0")
    with pytest.raises(AddressError):
        m.read("%MW0", "Real")


INT_TYPES = [t for t in TYPES.values() if t.name not in ("Bool", "Real")]


@SETTINGS
@given(st.sampled_from(INT_TYPES), st.integers(0, 60), st.data())
def test_write_touches_only_its_bytes(dtype, byte, data):
    m = Memory()
    before = bytes(m.areas["M"])
    value = data.draw(st.integers(int(dtype.lo), int(dtype.hi)))
    addr = f"%M{dtype.width}{byte}"
    m.write(addr, value, dtype.name)
    assert m.read(addr, dtype.name) == value
    n = {"B": 1, "W": 2, "D": 4}[dtype.width]
    after = bytes(m.areas["M"])
    assert after[:byte] == before[:byte] and after[byte + n:] == before[byte + n:]
    assert int.from_bytes(after[byte:byte + n], "big", signed=dtype.lo < 0) == value


@SETTINGS
@given(st.integers(0, 100), st.integers(0, 7), st.booleans(), st.binary(min_size=1, max_size=1))
def test_bit_write_changes_only_that_bit(byte, bit, value, initial):
    m = Memory()
    m.areas["M"][byte] = initial[0]
    m.write(f"%M{byte}.{bit}", value)
    assert m.read(f"%M{byte}.{bit}") is value
    assert (m.areas["M"][byte] ^ initial[0]) & ~(1 << bit) == 0
