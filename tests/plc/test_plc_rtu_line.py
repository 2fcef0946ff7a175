"""The one RTU line layer: character and t1.5 / t3.5 times, CRC-16/MODBUS, frame lengths, parity at the edge.

Figures are typed from "MODBUS over Serial Line" V1.02 §2.5 and the CRC from known
frames and an independent implementation (modbus-tk), never from the module itself.
"""
from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from plc import rtu_line
from plc.rtu_line import (
    LineFormat,
    announced_length,
    announced_request_length,
    crc16,
    crc_ok,
    parse_parity,
    reply_length,
    request_length,
)

modbus_tk_utils = pytest.importorskip("modbus_tk.utils", reason="modbus-tk not installed (pip install '.[test]')")


@pytest.mark.parametrize("line,char_ns,t15_ns,t35_ns", [
    # 9600 Bd 8N1: 10 bits = 1,041,666.7 ns; t1.5 = 1,562,500 ns; t3.5 = 3,645,833.3 ns, each rounded down once
    (LineFormat(9600, "N", 1), 1_041_666, 1_562_500, 3_645_833),
    # the standard's 11-bit characters: 8E1, 8O1, 8N2 at 9600 Bd: t3.5 = 3.5 * 11 / 9600 s = 4,010,416.7 ns
    (LineFormat(9600, "E", 1), 1_145_833, 1_718_750, 4_010_416),
    (LineFormat(9600, "O", 1), 1_145_833, 1_718_750, 4_010_416),
    (LineFormat(9600, "N", 2), 1_145_833, 1_718_750, 4_010_416),
    # 19200 Bd is the last rate with computed times: 8E1 t3.5 = 3.5 * 11 / 19200 s = 2,005,208.3 ns
    (LineFormat(19200, "E", 1), 572_916, 859_375, 2_005_208),
    # above 19200 Bd the times are fixed: 750 us and 1750 us
    (LineFormat(38400, "E", 1), 286_458, 750_000, 1_750_000),
    (LineFormat(115200, "N", 1), 86_805, 750_000, 1_750_000),
])
def test_character_and_silence_times(line, char_ns, t15_ns, t35_ns):
    assert (line.char_ns, line.t15_ns, line.t35_ns) == (char_ns, t15_ns, t35_ns)


def test_the_two_old_copies_disagreed_and_the_one_left_rounds_once():
    line = LineFormat()
    assert line.t35_ns == 3_645_833 != 7 * line.char_ns // 2  # 3,645,831: a rounded character time multiplied up
    assert line.t15_ns == 1_562_500 != 3 * line.char_ns // 2


@pytest.mark.parametrize("baud", [300, 1200, 4800, 9600, 19200])
@pytest.mark.parametrize("parity,stop_bits", [("N", 1), ("E", 1), ("N", 2)])
def test_times_are_the_exact_multiple_rounded_down(baud, parity, stop_bits):
    line = LineFormat(baud, parity, stop_bits)
    bits = 10 if (parity, stop_bits) == ("N", 1) else 11
    for chars, got in ((1, line.char_ns), (1.5, line.t15_ns), (3.5, line.t35_ns)):
        exact = chars * bits * 1e9 / baud
        assert exact - 1 < got <= exact


def test_wire_limit_at_9600_8n1_matches_spec():
    # SPEC §4: read 1 register 43.6 transactions/s, read 10 registers 24.0/s, write single register 41.7/s
    line = LineFormat(9600)
    assert line.wire_limit_tx_per_s(8, 7) == pytest.approx(43.6, abs=0.05)
    assert line.wire_limit_tx_per_s(8, 25) == pytest.approx(24.0, abs=0.05)
    assert line.wire_limit_tx_per_s(8, 8) == pytest.approx(41.7, abs=0.05)


def test_crc_check_value_and_known_frames():
    assert crc16(b"123456789") == 0x4B37
    # read 10 holding registers from 0 of slave 1: the classic frame 01 03 00 00 00 0A C5 CD
    assert rtu_line.with_crc(bytes.fromhex("01030000000A")) == bytes.fromhex("01030000000AC5CD")
    assert rtu_line.with_crc(bytes.fromhex("010300000001")) == bytes.fromhex("0103000000018 40A".replace(" ", ""))
    assert crc_ok(bytes.fromhex("01030000000AC5CD"))
    assert not crc_ok(bytes.fromhex("01030000000ACDC5")) and not crc_ok(b"\x01\x03")


@given(st.binary(max_size=256))
def test_crc_agrees_with_modbus_tk(data):
    # modbus-tk's calculate_crc returns the two CRC bytes in wire order, packed big-endian
    assert crc16(data).to_bytes(2, "little") == modbus_tk_utils.calculate_crc(data).to_bytes(2, "big")


def test_frame_lengths():
    assert [reply_length(fc, 10) for fc in (1, 2, 3, 4, 5, 6, 15, 16)] == [7, 7, 25, 25, 8, 8, 8, 8]
    assert reply_length(1, 8) == 6 and reply_length(1, 9) == 7 and reply_length(3, 125) == 255
    assert reply_length(23, 1) is None and rtu_line.EXCEPTION_REPLY_LENGTH == 5
    assert [request_length(fc, 10) for fc in (1, 2, 3, 4, 5, 6, 15, 16)] == [8, 8, 8, 8, 8, 8, 11, 29]
    assert request_length(16, 123) == 255 and request_length(8, 1) is None
    assert rtu_line.MAX_ADU_BYTES == 256 and rtu_line.MIN_ADU_BYTES == 4


def test_announced_length_of_a_reply_head():
    assert announced_length(b"\x01\x03") is None                      # too short to tell
    assert announced_length(b"\x01\x03\x14") == 25                     # 20 data bytes
    assert announced_length(b"\x01\x01\x02") == 7
    assert announced_length(b"\x01\x06\x00") == announced_length(b"\x01\x10\x00") == 8
    assert announced_length(b"\x01\x83\x02") == 5                      # exception
    assert announced_length(b"\x01\x2b\x0e") is None                   # a code the layer does not know


def test_announced_length_of_a_request_head():
    """What a slave behind a USB adapter delimits requests by: the function code, and for FC15/16 the byte count."""
    assert announced_request_length(b"\x01") is None                          # no function code yet
    assert [announced_request_length(bytes([1, fc])) for fc in (1, 2, 3, 4, 5, 6)] == [8] * 6
    assert announced_request_length(b"\x01\x10\x00\x00\x00\x02") is None   # FC16: byte count not in yet
    assert announced_request_length(b"\x01\x10\x00\x00\x00\x02\x04") == 13
    assert announced_request_length(b"\x01\x0f\x00\x00\x00\x0a\x02") == 11 == request_length(15, 10)
    assert announced_request_length(b"\x01\x11") == 4                         # report server id: id, FC, CRC
    assert announced_request_length(b"\x01\x2b\x0e") is None                 # a code the layer does not know
    assert rtu_line.request_head_length(16) == 7 and rtu_line.request_head_length(0x2B) is None


@pytest.mark.parametrize("given_,parity", [("N", "N"), ("e", "E"), (" O ", "O"), (0, "N"), (1, "O"), (2, "E")])
def test_parity_spellings_at_the_edge(given_, parity):
    assert parse_parity(given_) == parity


@pytest.mark.parametrize("bad", ["X", "none", "", 3, -1, True, None, 1.0])
def test_bad_parity_is_a_clear_error(bad):
    with pytest.raises(ValueError, match="parity must be N, E or O"):
        parse_parity(bad)


def test_line_format_takes_one_representation():
    with pytest.raises(ValueError, match="parity must be N, E or O"):
        LineFormat(9600, 2)  # the S7 number goes through parse_parity first
    for bad in ({"baud": 0}, {"stop_bits": 3}, {"data_bits": 7}, {"baud": 9600.0}):
        with pytest.raises(ValueError):
            LineFormat(**bad)
    assert LineFormat(19200, parse_parity(2)).serial_kwargs() == {
        "baudrate": 19200, "bytesize": 8, "parity": "E", "stopbits": 1}


def test_sleep_until_waits_for_an_absolute_deadline(monkeypatch):
    now, naps = [0], []

    def fake_sleep(s):
        naps.append(s)
        now[0] += int(s * 1e9) + 1

    monkeypatch.setattr(rtu_line.time, "sleep", fake_sleep)
    rtu_line.sleep_until(5_000_000, lambda: now[0])
    rtu_line.sleep_until(1_000_000, lambda: now[0])  # already past: no sleep
    assert naps == [0.005] and now[0] > 5_000_000
