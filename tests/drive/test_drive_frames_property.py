"""Hypothesis: random valid and invalid request frames against an independent oracle.

The oracle below restates the rules from the Modbus standard and SPEC §4 on its own
(it shares only the profile's value encoding with the emulator): the right reply or
exception, silence where the standard demands it, never a crash, never another id.
"""
from __future__ import annotations

from hypothesis import given, settings, strategies as st

from drive_sim import rtu
from plc import rtu_line
from drive_sim.drive import Drive
from rig.profile import Role, load_profile
from drive_sim.slave import RtuSlave

NFO = load_profile("nfo-sinus")
BASES = {NFO.base_address(f): f for f in NFO.fields}
MY_ID = 1


def oracle(frame: bytes, bus_mode: bool) -> tuple[str, int | None]:
    """('silent', None) | ('exception', code) | ('ok', reply length)."""
    if not 4 <= len(frame) <= 256 or rtu_line.crc16(frame[:-2]) != int.from_bytes(frame[-2:], "little"):
        return "silent", None
    sid, pdu = frame[0], frame[1:-2]
    fc = pdu[0]
    if sid not in (0, MY_ID) or fc == 0 or fc >= 0x80:
        return "silent", None
    body = pdu[1:]
    if fc in (3, 4, 6) and len(body) != 4:
        return "silent", None
    if fc == 16 and (len(body) < 5 or len(body) != 5 + body[4]):
        return "silent", None
    if sid == 0:
        return "silent", None
    if fc not in (3, 4, 6, 16):
        return "exception", 1
    address = int.from_bytes(body[0:2], "big")
    if fc in (3, 4):
        count = int.from_bytes(body[2:4], "big")
        if not 1 <= count <= 125:
            return "exception", 3
        f = BASES.get(address)
        if f is None or count > f.words:
            return "exception", 2
        return "ok", 5 + 2 * count
    if fc == 6:
        values = [int.from_bytes(body[2:4], "big")]
    else:
        count = int.from_bytes(body[2:4], "big")
        if not 1 <= count <= 123 or body[4] != 2 * count:
            return "exception", 3
        values = [int.from_bytes(body[5 + 2 * i: 7 + 2 * i], "big") for i in range(count)]
    f = BASES.get(address)
    if f is None or len(values) > f.words or f.access != "read-write" or len(values) != f.words:
        return "exception", 2
    v = f.decode(values)
    if (f.min is not None and v < f.min) or (f.max is not None and v > f.max):
        return "exception", 3
    if f.role != Role.mode and not bus_mode:
        return "exception", 1
    if f.role == Role.mode and int(v) not in (1, 2, 3):
        return "exception", 3
    if f.role == Role.command and int(v) not in (0, 0x081, 0x101):
        return "exception", 3
    return "ok", 8


near_bases = st.sampled_from(sorted(BASES)).flatmap(lambda b: st.integers(max(b - 2, 0), b + 4))
addresses = st.one_of(near_bases, st.integers(0, 0xFFFF))
values = st.one_of(st.integers(0, 0xFFFF), st.sampled_from([0, 1, 2, 3, 0x081, 0x101, 300, 601]))


@st.composite
def frames(draw) -> bytes:
    sid = draw(st.one_of(st.just(MY_ID), st.sampled_from([0, 2, 247, 248, 255]), st.integers(0, 255)))
    fc = draw(st.one_of(st.sampled_from([3, 4, 6, 16]), st.integers(0, 255)))
    addr = draw(addresses)
    if fc in (3, 4):
        body = addr.to_bytes(2, "big") + draw(st.one_of(st.sampled_from([0, 1, 2, 3, 4, 125, 126, 0xFFFF]), st.integers(0, 0xFFFF))).to_bytes(2, "big")
    elif fc == 6:
        body = addr.to_bytes(2, "big") + draw(values).to_bytes(2, "big")
    elif fc == 16:
        vals = draw(st.lists(values, min_size=0, max_size=4))
        count = draw(st.one_of(st.just(len(vals)), st.sampled_from([0, 123, 124]), st.integers(0, 130)))
        nbytes = draw(st.one_of(st.just(2 * len(vals)), st.integers(0, 255)))
        body = addr.to_bytes(2, "big") + count.to_bytes(2, "big") + bytes([nbytes]) + b"".join(
            v.to_bytes(2, "big") for v in vals)
    else:
        body = draw(st.binary(max_size=8))
    if draw(st.integers(0, 4)) == 0:  # a wrong length now and then
        body = draw(st.binary(max_size=6).map(lambda extra: body[: len(extra)] + extra))
    frame = rtu_line.with_crc(bytes([sid, fc]) + body)
    if draw(st.integers(0, 9)) == 0:  # a damaged CRC now and then
        frame = frame[:-1] + bytes([frame[-1] ^ draw(st.integers(1, 255))])
    if draw(st.integers(0, 19)) == 0:
        frame = frame[: draw(st.integers(0, len(frame)))]
    return frame


@st.composite
def valid_frames(draw) -> bytes:
    """Requests a master written for this drive would send: a known field, within its range."""
    f = draw(st.sampled_from(NFO.fields))
    base = NFO.base_address(f)
    if not f.writable or draw(st.booleans()):
        return rtu.read_request(MY_ID, base, draw(st.integers(1, f.words)), function=draw(st.sampled_from([3, 4])))
    if f.role == Role.mode:
        value = draw(st.sampled_from([1, 2, 3]))
    elif f.role == Role.command:
        value = draw(st.sampled_from([0, 0x081, 0x101]))
    else:
        value = draw(st.floats(f.min, f.max))
    regs = f.encode(value)
    if f.words == 1 and draw(st.booleans()):
        return rtu.write_single_request(draw(st.sampled_from([MY_ID, 0])), base, regs[0])
    return rtu.write_multiple_request(draw(st.sampled_from([MY_ID, 0])), base, regs)


@settings(max_examples=150, deadline=None)
@given(st.lists(st.one_of(valid_frames(), frames()), min_size=1, max_size=15), st.booleans())
def test_random_frames_get_what_the_standard_demands(seq, start_in_bus):
    drive = Drive(NFO, watchdog_ms=0, initial_mode="bus" if start_in_bus else "local")
    slave = RtuSlave(drive, MY_ID)
    for t, frame in enumerate(seq):
        expect, detail = oracle(frame, drive.in_bus_mode)
        reply = slave.handle_frame(frame, t * 1_000_000)
        if expect == "silent":
            assert reply is None, (frame.hex(), reply)
            continue
        assert reply is not None, frame.hex()
        out = reply.frame
        assert out[0] == MY_ID and rtu_line.crc_ok(out)
        if expect == "exception":
            assert (out[1], out[2], len(out)) == (frame[1] | 0x80, detail, 5), frame.hex()
        else:
            assert out[1] == frame[1] and len(out) == detail, frame.hex()
            if frame[1] in (6, 16):
                assert out[:6] == frame[:6]


@settings(max_examples=60, deadline=None)
@given(st.binary(max_size=40))
def test_arbitrary_bytes_never_crash_and_never_answer_another_id(junk):
    slave = RtuSlave(Drive(NFO, initial_mode="bus"), MY_ID)
    for frame in (junk, rtu_line.with_crc(junk)):
        reply = slave.handle_frame(frame, 0)
        assert reply is None or (reply.frame[0] == MY_ID == frame[0] and rtu_line.crc_ok(reply.frame))
