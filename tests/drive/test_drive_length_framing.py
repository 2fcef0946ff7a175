"""Length framing (`LengthFramer`): requests delimited by their announced length, in virtual time.

Behind a USB adapter a frame's bytes come in chunks 1-16 ms apart: gaps longer than
t1.5 and t3.5 that were never on the wire. The receiver ends a request to its id
when its length is in, waits for the rest up to the frame timeout, and falls back to
t3.5 of silence for what it cannot measure.
"""
from __future__ import annotations

import pytest
from hypothesis import given, settings, strategies as st

from drive_sim import rtu
from drive_sim.server import FRAME_TIMEOUT_NS, FrameAssembler, LengthFramer, make_framer
from plc import rtu_line

LINE = rtu_line.LineFormat(9600, "N", 1)
MS = 1_000_000
READ = rtu.read_request(1, 0x0400, 1)
WRITE16 = rtu.write_multiple_request(1, 0x0440, [1610, 2, 3])


def chunked(framer, data: bytes, cuts: list[int], gaps_ns: list[int], t0: int = 0) -> tuple[list, int]:
    """Feed `data` cut at `cuts`, chunk i arriving gaps_ns[i] after the one before; (frames closed, last stamp)."""
    out, t, edges = [], t0, [0, *cuts, len(data)]
    for i in range(len(edges) - 1):
        t += gaps_ns[i]
        out += framer.feed(data[edges[i]:edges[i + 1]], t)
    return out, t


def test_a_request_in_chunks_far_apart_ends_with_its_last_byte():
    """16 ms between chunks, four times t3.5: one frame, closed when its eighth byte came."""
    framer = LengthFramer(LINE, slave_id=1)
    out, end = chunked(framer, READ, [1, 3, 6], [0, 16 * MS, 16 * MS, 16 * MS])
    assert out == [(READ, None, end)] and framer.deadline() is None
    strict = FrameAssembler(LINE)
    out, end = chunked(strict, READ, [1, 3, 6], [0, 16 * MS, 16 * MS, 16 * MS])
    assert [f.data for f in out] + [strict.poll(end + LINE.t35_ns).data] == [READ[:1], READ[1:3], READ[3:6], READ[6:]]


def test_fc16_is_delimited_by_its_byte_count():
    framer = LengthFramer(LINE, slave_id=1)
    out, _ = chunked(framer, WRITE16, [2, 6, 7, 12], [0, 10 * MS, 10 * MS, 10 * MS, 10 * MS])
    assert [f.data for f in out] == [WRITE16] and len(WRITE16) == 9 + 6


def test_two_requests_in_one_read_are_two_frames():
    framer = LengthFramer(LINE, slave_id=1)
    assert framer.feed(READ + WRITE16[:5], 0) == [(READ, None, 0)]
    assert framer.feed(WRITE16[5:], 5 * MS) == [(WRITE16, None, 5 * MS)]


def test_a_truncated_request_is_dropped_after_the_frame_timeout_and_the_next_one_is_served():
    framer = LengthFramer(LINE, slave_id=1)
    assert framer.feed(READ[:5], 0) == []
    assert framer.deadline() == FRAME_TIMEOUT_NS
    assert framer.poll(FRAME_TIMEOUT_NS - 1) is None
    assert framer.poll(FRAME_TIMEOUT_NS) == (READ[:5], "partial", 0)
    # the master's retry, after its response timeout, is a frame of its own
    assert framer.feed(READ, 1000 * MS) == [(READ, None, 1000 * MS)]
    # a partial noticed only when the next request arrives is dropped just the same
    framer.feed(READ[:3], 2000 * MS)
    assert framer.feed(READ, 2000 * MS + FRAME_TIMEOUT_NS) == [(READ[:3], "partial", 2000 * MS),
                                                             (READ, None, 2000 * MS + FRAME_TIMEOUT_NS)]


def test_what_cannot_be_measured_falls_back_to_t35_of_silence():
    """Another id, an unknown function code: frames by silence, for the slave to ignore or answer with 01."""
    for frame in (rtu.read_request(7, 0x0400, 1), rtu_line.with_crc(b"\x01\x2b\x0e\x01\x00"),
                  rtu_line.with_crc(b"\x01\x10\x00\x00\x00\x7f\xfe" + bytes(254))):   # announces > 256 bytes
        framer = LengthFramer(LINE, slave_id=1)
        assert framer.feed(frame, 0) == [] and framer.deadline() == LINE.t35_ns
        assert framer.poll(LINE.t35_ns) == (frame, "too_long" if len(frame) > 256 else None, 0)
    # a head to this id whose function code is not in yet waits as long as any partial
    framer = LengthFramer(LINE, slave_id=1)
    framer.feed(READ[:1], 0)
    assert framer.deadline() == FRAME_TIMEOUT_NS


def test_with_no_id_given_requests_to_any_id_are_measured():
    frame = rtu.read_request(7, 0x0400, 1)
    out, end = chunked(LengthFramer(LINE, slave_id=None), frame, [3], [0, 12 * MS])
    assert out == [(frame, None, end)]


def test_broadcasts_are_measured_too():
    frame = rtu.write_single_request(0, 0x0440, 5)
    framer = LengthFramer(LINE, slave_id=1)
    out, end = chunked(framer, frame, [4], [0, 12 * MS])
    assert out == [(frame, None, end)]


def test_the_frame_timeout_is_at_least_t35_and_the_framing_is_named():
    slow = rtu_line.LineFormat(300)
    assert LengthFramer(slow, 1, frame_timeout_ns=0).frame_timeout_ns == slow.t35_ns
    assert make_framer("length", LINE, 1).framing == "length"
    assert make_framer("strict", LINE, 1).framing == "strict"
    with pytest.raises(ValueError, match="length, strict"):
        make_framer("guess", LINE, 1)


@settings(max_examples=80, deadline=None)
@given(st.data())
def test_any_chunking_within_the_frame_timeout_gives_the_requests_back_whole(data):
    """Requests cut anywhere, chunks up to just under the frame timeout apart, t3.5 or more between requests."""
    frames = data.draw(st.lists(st.sampled_from([READ, WRITE16, rtu.write_single_request(1, 0x0294, 3)]),
                                min_size=1, max_size=4))
    framer, t, got = LengthFramer(LINE, slave_id=1), 0, []
    for frame in frames:
        cuts = sorted(data.draw(st.sets(st.integers(1, len(frame) - 1), max_size=len(frame) - 1)))
        gaps = [data.draw(st.integers(LINE.t35_ns, 200 * MS))] + \
            data.draw(st.lists(st.integers(0, FRAME_TIMEOUT_NS - 1), min_size=len(cuts), max_size=len(cuts)))
        out, t = chunked(framer, frame, cuts, gaps, t)
        got += out
    assert [(f.data, f.voided) for f in got] == [(f, None) for f in frames]
