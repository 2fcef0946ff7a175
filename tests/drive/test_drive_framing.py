"""Frame delimiting by silence (t1.5 / t3.5), in virtual time."""
from __future__ import annotations

from hypothesis import given, settings, strategies as st

from drive_sim import rtu
from drive_sim.server import FrameAssembler

LINE = rtu.LineFormat(9600, "N", 1)
FRAME = rtu.read_request(1, 0x0400, 1)


def feed_chars(asm: FrameAssembler, data: bytes, t0: int, gaps: list[int]) -> int:
    """Feed byte i at t0 + sum(gaps[:i]); returns the time of the last byte."""
    t = t0
    for i, b in enumerate(data):
        if i:
            t += gaps[i - 1]
        asm.feed(bytes([b]), t)
    return t


def test_times_follow_the_standard():
    assert LINE.char_ns == 1_041_666
    assert LINE.t15_ns == 1_562_499 and LINE.t35_ns == 3_645_831
    fast = rtu.LineFormat(115200)
    assert (fast.t15_ns, fast.t35_ns) == (750_000, 1_750_000)


def test_a_frame_ends_only_after_t35_of_silence():
    asm = FrameAssembler(LINE, t15_slack_ns=0)
    end = feed_chars(asm, FRAME, 0, [LINE.char_ns] * 7)
    assert asm.deadline() == end + LINE.t35_ns
    assert asm.poll(end + LINE.t35_ns - 1) is None
    assert asm.poll(end + LINE.t35_ns) == (FRAME, False)
    assert asm.poll(end + 10 * LINE.t35_ns) is None and asm.deadline() is None


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_gaps_decide_one_frame_void_or_two(data):
    slack = data.draw(st.sampled_from([0, 1_000_000]))
    asm = FrameAssembler(LINE, t15_slack_ns=slack)
    short = st.integers(0, LINE.t15_ns + slack)
    gaps = data.draw(st.lists(short, min_size=7, max_size=7))
    k = data.draw(st.integers(0, 6))
    kind = data.draw(st.sampled_from(["ok", "void", "split"]))
    if kind == "void":
        gaps[k] = data.draw(st.integers(LINE.t15_ns + slack + 1, LINE.t35_ns - 1))
    elif kind == "split":
        gaps[k] = data.draw(st.integers(LINE.t35_ns, 10 * LINE.t35_ns))
    t = 0
    out = []
    for i, b in enumerate(FRAME):
        if i:
            t += gaps[i - 1]
        if (got := asm.poll(t)) is not None:
            out.append(got)
        asm.feed(bytes([b]), t)
    out.append(asm.poll(t + LINE.t35_ns))
    if kind == "ok":
        assert out == [(FRAME, False)]
    elif kind == "void":
        assert out == [(FRAME, True)]
    else:
        assert out == [(FRAME[: k + 1], False), (FRAME[k + 1:], False)]


def test_an_overlong_frame_is_voided():
    asm = FrameAssembler(LINE)
    asm.feed(bytes(300), 0)
    assert asm.poll(LINE.t35_ns) == (bytes(300), True)


def test_a_late_reader_does_not_void_a_frame_sent_at_wire_speed():
    asm = FrameAssembler(LINE, t15_slack_ns=0)
    asm.feed(FRAME[:2], 0)
    # the next three bytes came at character time but we only woke 3 characters later
    asm.feed(FRAME[2:5], 3 * LINE.char_ns)
    asm.feed(FRAME[5:], 6 * LINE.char_ns)
    assert asm.poll(6 * LINE.char_ns + LINE.t35_ns) == (FRAME, False)
    # one byte alone after the same wait is a real gap
    asm.feed(FRAME[:2], 0)
    asm.feed(FRAME[2:3], 3 * LINE.char_ns)
    assert asm.poll(3 * LINE.char_ns + LINE.t35_ns) == (FRAME[:3], True)


def test_parity_lengthens_the_character_and_with_it_the_frame_gaps():
    """8E1 (the S7's PARITY 2) has 11-bit characters: a gap that voids an 8N1 frame is inside t1.5 at 8E1.

    Checked at frame level, since this kernel's pseudo-terminals refuse even parity.
    """
    even = rtu.LineFormat(9600, "E", 1)
    assert even.bits_per_char == 11 == rtu.LineFormat(9600, "N", 2).bits_per_char
    assert even.char_ns == 11 * 10**9 // 9600 and even.t35_ns > LINE.t35_ns
    gap = (LINE.t15_ns + even.t15_ns) // 2  # beyond 8N1's t1.5, within 8E1's
    results = []
    for line in (LINE, even):
        asm = FrameAssembler(line, t15_slack_ns=0)
        end = feed_chars(asm, FRAME, 0, [line.char_ns] * 3 + [gap] + [line.char_ns] * 3)
        results.append(asm.poll(end + line.t35_ns))
    assert results == [(FRAME, True), (FRAME, False)]
