"""The RTU slave at frame level: functions, ADI rules, silence, broadcast, injected faults."""
from __future__ import annotations

import pytest

from drive_sim import rtu
from plc import rtu_line
from drive_sim.drive import Drive
from drive_sim.faults import FaultConfig, FaultKind, Faults
from drive_sim.slave import Reply, RtuSlave, describe


def exception_of(reply: Reply) -> int | None:
    return reply.frame[2] if reply.frame[1] & 0x80 else None


def test_crc_matches_the_check_value():
    assert rtu_line.crc16(b"123456789") == 0x4B37
    # a textbook frame: read 1 register at 0 from slave 1 -> 84 0A on the wire
    assert rtu.read_request(1, 0, 1).hex() == "01030000000184 0a".replace(" ", "")


def test_character_times_and_wire_limits():
    line = rtu_line.LineFormat(9600, "N", 1)
    assert line.char_bits == 10 and rtu_line.LineFormat(9600, "E", 1).char_bits == 11
    assert rtu_line.LineFormat(9600, "N", 2).char_bits == 11
    assert rtu_line.LineFormat(38400).t35_ns == 1_750_000 and rtu_line.LineFormat(38400).t15_ns == 750_000
    assert line.wire_limit_tx_per_s(8, 7) == pytest.approx(43.6, abs=0.05)
    assert line.wire_limit_tx_per_s(8, 25) == pytest.approx(24.0, abs=0.05)
    assert line.wire_limit_tx_per_s(8, 8) == pytest.approx(41.7, abs=0.05)


def test_read_holding_and_input_registers(slave, bus_drive, reg):
    bus_drive.setpoint_hz = 33.5
    for fc in (3, 4):
        r = slave.handle_frame(rtu.read_request(1, reg("setpoint_hz"), 1, function=fc), 0)
        assert r.frame == rtu_line.with_crc(bytes([1, fc, 2]) + (335).to_bytes(2, "big"))
        assert r.delay_ns == 0


def test_write_single_and_multiple_echo_and_take_effect(slave, bus_drive, reg):
    req = rtu.write_single_request(1, reg("setpoint_hz"), 251)
    assert slave.handle_frame(req, 0).frame == req
    assert bus_drive.setpoint_hz == pytest.approx(25.1)
    req = rtu.write_multiple_request(1, reg("preset_4"), [3450])
    r = slave.handle_frame(req, 0)
    assert r.frame == rtu_line.with_crc(req[:6])
    assert bus_drive.presets_hz[3] == pytest.approx(34.5)


def test_32bit_adi_reads_high_word_first(slave, bus_drive, nfo, reg):
    bus_drive.operating_ns = 3600 * 10**9 * 700          # 700 h = 70000 in h x100
    r = slave.handle_frame(rtu.read_request(1, reg("operating_h"), 2), 0)
    assert r.frame[3:7] == (70000).to_bytes(4, "big")


@pytest.mark.parametrize("offset, count", [(1, 1), (2, 1), (3, 1), (0, 2), (0, 5), (-4, 1)])
def test_adi_access_rules_give_exception_02(slave, reg, offset, count):
    """FREQ_OUT is one register: start off its base, or more than its words -> 02."""
    r = slave.handle_frame(rtu.read_request(1, reg("output_hz") + offset, count), 0)
    if (offset, count) == (-4, 1):   # the register of ADI 124 is a valid base
        assert exception_of(r) is None
    else:
        assert exception_of(r) == 2


def test_adi_access_rules_for_a_32bit_adi(slave, reg):
    base = reg("current_a")
    assert exception_of(slave.handle_frame(rtu.read_request(1, base, 2), 0)) is None
    assert exception_of(slave.handle_frame(rtu.read_request(1, base, 1), 0)) is None
    assert exception_of(slave.handle_frame(rtu.read_request(1, base, 3), 0)) == 2
    assert exception_of(slave.handle_frame(rtu.read_request(1, base + 1, 1), 0)) == 2
    assert exception_of(slave.handle_frame(rtu.read_request(1, 0x020C + 4 * 999, 1), 0)) == 2  # unknown ADI


def test_writes_refused_read_only_partial_and_out_of_range(slave, reg):
    assert exception_of(slave.handle_frame(rtu.write_single_request(1, reg("output_hz"), 1), 0)) == 2
    assert exception_of(slave.handle_frame(rtu.write_single_request(1, reg("setpoint_hz"), 2000), 0)) == 3
    assert exception_of(slave.handle_frame(rtu.write_multiple_request(1, reg("setpoint_hz"), [1, 2]), 0)) == 2


def test_bus_mode_rule_on_the_wire(nfo, reg):
    s = RtuSlave(Drive(nfo), 1)
    r = s.handle_frame(rtu.write_single_request(1, reg("setpoint_hz"), 300), 0)
    assert exception_of(r) == nfo.exceptions.not_in_bus_mode
    assert s.handle_frame(rtu.write_single_request(1, reg("mode"), 3), 0).frame[1] == 6
    assert exception_of(s.handle_frame(rtu.write_single_request(1, reg("setpoint_hz"), 300), 0)) is None


def test_silence_for_other_ids_bad_crc_short_and_malformed(slave, reg):
    req = rtu.read_request(1, reg("output_hz"), 1)
    for sid in (2, 247, 248, 255):
        assert slave.handle_frame(rtu.read_request(sid, reg("output_hz"), 1), 0) is None
    assert slave.handle_frame(req[:-1] + bytes([req[-1] ^ 1]), 0) is None
    assert slave.handle_frame(req[:3], 0) is None
    assert slave.handle_frame(rtu_line.with_crc(req[:-2] + b"\x00"), 0) is None   # 9-byte FC3: framing error
    assert slave.handle_frame(rtu.write_multiple_request(1, reg("setpoint_hz"), [1] * 124), 0) is None  # 257 bytes
    assert slave.stats["other_id"] == 4 and slave.stats["bad_crc"] == 1 and slave.stats["framing"] == 1
    assert slave.stats["too_long"] == 1


def test_unknown_function_and_bad_quantity(slave, reg):
    r = slave.handle_frame(rtu_line.with_crc(bytes([1, 0x2B, 0x0E, 1, 0])), 0)
    assert r.frame == rtu_line.with_crc(bytes([1, 0xAB, 1]))
    assert exception_of(slave.handle_frame(rtu.read_request(1, reg("output_hz"), 0), 0)) == 3
    assert exception_of(slave.handle_frame(rtu.read_request(1, reg("output_hz"), 126), 0)) == 3
    bad16 = rtu_line.with_crc(bytes([1, 16]) + reg("setpoint_hz").to_bytes(2, "big") + b"\x00\x02\x02\x01\x2c")
    assert exception_of(slave.handle_frame(bad16, 0)) == 3    # count 2 but byte count 2


def test_broadcast_writes_are_applied_and_never_answered(slave, bus_drive, reg):
    assert slave.handle_frame(rtu.write_single_request(0, reg("setpoint_hz"), 222), 0) is None
    assert bus_drive.setpoint_hz == pytest.approx(22.2)
    assert slave.handle_frame(rtu.write_multiple_request(0, reg("preset_1"), [1500]), 0) is None
    assert bus_drive.presets_hz[0] == pytest.approx(15.0)
    assert slave.handle_frame(rtu.read_request(0, reg("output_hz"), 1), 0) is None
    assert slave.handle_frame(rtu.write_single_request(0, reg("output_hz"), 1), 0) is None  # refused, silent


def test_valid_requests_feed_the_watchdog_and_foreign_ones_do_not(nfo, reg):
    d = Drive(nfo, watchdog_ms=500, initial_mode="bus")
    s = RtuSlave(d, 1)
    s.handle_frame(rtu.write_single_request(1, reg("command"), 0x101), 0)
    S = 1_000_000_000
    for k in range(1, 20):
        s.handle_frame(rtu.read_request(1, reg("output_hz"), 1), k * 400_000_000)
        d.advance(k * 400_000_000, 0.0)
    assert d.running and d.fault_code == 0
    t = 20 * 400_000_000
    for k in range(5):
        s.handle_frame(rtu.read_request(2, reg("output_hz"), 1), t + k * 200_000_000)   # to another drive
    d.advance(t + S, 0.0)
    assert not d.running and d.fault_code == nfo.fault_codes.comm_loss


def test_turnaround_goes_into_the_delay(bus_drive, reg):
    s = RtuSlave(bus_drive, 1, turnaround_ns=5_000_000)
    assert s.handle_frame(rtu.read_request(1, reg("output_hz"), 1), 0).delay_ns == 5_000_000


# --- injected faults -----------------------------------------------------------

@pytest.fixture
def faulty(bus_drive):
    return RtuSlave(bus_drive, 1, faults=Faults(FaultConfig(late_ms=700, exception_code=6, seed=3)))


def test_fault_no_reply_still_executes(faulty, bus_drive, reg):
    faulty.faults.inject("no_reply")
    assert faulty.handle_frame(rtu.write_single_request(1, reg("setpoint_hz"), 111), 0) is None
    assert bus_drive.setpoint_hz == pytest.approx(11.1)
    assert faulty.faults.counts["no_reply"] == 1


def test_fault_late_reply(faulty, reg):
    faulty.faults.inject(FaultKind.late_reply)
    r = faulty.handle_frame(rtu.read_request(1, reg("output_hz"), 1), 0)
    assert r.delay_ns == 700_000_000 and rtu_line.crc_ok(r.frame)


def test_fault_crc_error_and_garbled_byte_fail_the_crc(faulty, reg):
    clean = faulty.handle_frame(rtu.read_request(1, reg("output_hz"), 1), 0).frame
    faulty.faults.inject("crc_error")
    bad = faulty.handle_frame(rtu.read_request(1, reg("output_hz"), 1), 0).frame
    assert bad[:-2] == clean[:-2] and not rtu_line.crc_ok(bad)
    faulty.faults.inject("garbled_byte", times=5)
    for _ in range(5):
        g = faulty.handle_frame(rtu.read_request(1, reg("output_hz"), 1), 0).frame
        assert len(g) == len(clean) and g[-2:] == clean[-2:] and g != clean and not rtu_line.crc_ok(g)
        assert sum(bin(a ^ b).count("1") for a, b in zip(g, clean)) == 1
    assert faulty.faults.counts["garbled_byte"] == 5 and faulty.faults.counts["crc_error"] == 1


def test_fault_exception_reply_refuses_the_request(faulty, bus_drive, reg):
    faulty.faults.inject("exception_reply")
    r = faulty.handle_frame(rtu.write_single_request(1, reg("setpoint_hz"), 444), 0)
    assert r.frame == rtu_line.with_crc(bytes([1, 0x86, 6]))
    assert bus_drive.setpoint_hz == 0.0


def test_fault_wrong_slave_id(faulty, reg):
    faulty.faults.inject("wrong_id")
    r = faulty.handle_frame(rtu.read_request(1, reg("output_hz"), 1), 0)
    assert r.frame[0] == 2 and rtu_line.crc_ok(r.frame)


def test_fault_probabilities_are_drawn_reproducibly_and_counted(bus_drive, reg):
    def run(seed):
        s = RtuSlave(bus_drive, 1, faults=Faults(FaultConfig(no_reply=0.2, crc_error=0.2, seed=seed)))
        out = [s.handle_frame(rtu.read_request(1, reg("output_hz"), 1), 0) for _ in range(300)]
        return out, s.faults.counts
    a, counts = run(7)
    b, _ = run(7)
    assert [r and r.frame for r in a] == [r and r.frame for r in b]
    assert counts["no_reply"] == sum(r is None for r in a)
    assert counts["crc_error"] == sum(r is not None and not rtu_line.crc_ok(r.frame) for r in a)
    assert 30 < counts["no_reply"] < 90 and 30 < counts["crc_error"] < 90


def test_fault_config_rejects_impossible_settings():
    with pytest.raises(ValueError, match="more than 1"):
        FaultConfig(no_reply=0.6, crc_error=0.6)
    with pytest.raises(ValueError):
        FaultConfig(bogus=1)


def test_describe_names_the_field_and_the_s7_address(nfo, reg):
    req = rtu.read_request(1, reg("output_hz"), 1)
    text = describe(req, nfo)
    assert "FREQ_OUT" in text and f"S7 {40001 + reg('output_hz')}" in text
    assert "[assumed]" in describe(rtu.read_request(1, reg("preset_1"), 1), nfo)
    assert "exception 02" in describe(rtu_line.with_crc(bytes([1, 0x83, 2])), nfo, req)


def test_a_malformed_frame_does_not_feed_the_watchdog(nfo, reg):
    d = Drive(nfo, watchdog_ms=500, initial_mode="bus")
    s = RtuSlave(d, 1)
    s.handle_frame(rtu.write_single_request(1, reg("command"), 0x101), 0)
    junk = rtu_line.with_crc(rtu.read_request(1, reg("output_hz"), 1)[:-2] + b"\x00")   # FC3 with 5 data bytes
    s.handle_frame(junk, 400_000_000)
    d.advance(700_000_000, 0.0)
    assert d.fault_code == nfo.fault_codes.comm_loss


def test_describe_uses_the_input_register_base_for_fc4(nfo, reg):
    assert f"S7 {30001 + reg('output_hz')}" in describe(rtu.read_request(1, reg("output_hz"), 1, function=4), nfo)


def test_exit_counters_count_every_exception_reply_by_its_code(nfo, reg):
    """Issue 11, item 12: eleven 01 replies (unknown function codes and local-mode refusals) count 11."""
    from drive_sim.drive import Drive

    s = RtuSlave(Drive(nfo, initial_mode="local"), 1, faults=Faults(FaultConfig(exception_code=6)))
    for fc in (1, 2, 5, 7, 8, 11, 15, 17):  # not served by this drive: 01
        assert exception_of(s.handle_frame(rtu_line.with_crc(bytes([1, fc, 0, 0, 0, 1])), 0)) == 1
    for _ in range(3):  # a setpoint outside bus mode: the profile's 01
        assert exception_of(s.handle_frame(rtu.write_single_request(1, reg("setpoint_hz"), 100), 0)) == 1
    s.faults.inject("exception_reply", 2)  # injected busy replies count as what they are on the wire
    for _ in range(2):
        assert exception_of(s.handle_frame(rtu.read_request(1, reg("output_hz"), 1), 0)) == 6
    assert exception_of(s.handle_frame(rtu.read_request(1, reg("output_hz") + 1, 1), 0)) == 2
    assert (s.stats["exception_01"], s.stats["exception_06"], s.stats["exception_02"]) == (11, 2, 1)
    assert s.stats["exceptions"] == 14
