"""Strict framing: frames delimited by silence (t1.5 / t3.5), in virtual time.

Times are arrivals: a byte is seen when its stop bit ends, so two bytes sent back to
back arrive one character time apart, and the idle time between them is the arrival
gap minus one character.
"""
from __future__ import annotations

from pathlib import Path

from hypothesis import given, settings, strategies as st

from drive_sim import rtu
from plc import rtu_line
from drive_sim.server import FrameAssembler

LINE = rtu_line.LineFormat(9600, "N", 1)
FRAME = rtu.read_request(1, 0x0400, 1)


def feed_chars(asm: FrameAssembler, data: bytes, t0: int, gaps: list[int]) -> int:
    """Feed byte i at t0 + sum(gaps[:i]) (arrival gaps); returns the time of the last byte."""
    t = t0
    for i, b in enumerate(data):
        if i:
            t += gaps[i - 1]
        asm.feed(bytes([b]), t)
    return t


def test_times_follow_the_standard():
    # 9600 Bd 8N1: 10 bits = 1.0417 ms a character; t1.5 = 1.5625 ms, t3.5 = 3.6458 ms, each rounded down once
    assert LINE.char_ns == 1_041_666
    assert LINE.t15_ns == 1_562_500 and LINE.t35_ns == 3_645_833
    fast = rtu_line.LineFormat(115200)
    assert (fast.t15_ns, fast.t35_ns) == (750_000, 1_750_000)


def test_a_frame_ends_only_after_t35_of_silence():
    asm = FrameAssembler(LINE, t15_slack_ns=0)
    end = feed_chars(asm, FRAME, 0, [LINE.char_ns] * 7)
    assert asm.deadline() == end + LINE.t35_ns
    assert asm.poll(end + LINE.t35_ns - 1) is None
    assert asm.poll(end + LINE.t35_ns) == (FRAME, None, end)
    assert asm.poll(end + 10 * LINE.t35_ns) is None and asm.deadline() is None


def test_t15_is_measured_on_the_idle_time_alone():
    """Letter of the standard (no slack): 0.6 ms of idle between characters is allowed at 9600 Bd.

    Arrivals 1.0417 + 0.6 = 1.64 ms apart are more than t1.5 (1.5625 ms) apart, yet the line
    was idle only 0.6 ms; the frame is void only once the idle time itself exceeds 1.5625 ms.
    """
    for idle_ns, voided in ((600_000, None), (1_562_000, None), (1_563_000, "t15")):
        asm = FrameAssembler(LINE, t15_slack_ns=0)
        end = feed_chars(asm, FRAME, 0, [LINE.char_ns, LINE.char_ns + idle_ns] + [LINE.char_ns] * 5)
        assert asm.poll(end + LINE.t35_ns) == (FRAME, voided, end), idle_ns


def test_a_frame_is_closed_by_its_last_arrival_however_late_it_is_noticed():
    """Issue 11, item 5: a reader that gets to the line late must not merge two frames."""
    asm = FrameAssembler(LINE, t15_slack_ns=0)
    junk = bytes.fromhex("ff0055")
    asm.feed(junk, 1_000_000)
    # nobody polled in between: the next frame's stamp is the first news of the silence
    closed = asm.feed(FRAME, 1_000_000 + 6_000_000)
    assert closed == [(junk, None, 1_000_000)]
    assert asm.poll(7_000_000 + LINE.t35_ns) == (FRAME, None, 7_000_000)
    # two whole frames stamped 5 ms apart are two frames
    asm.feed(FRAME, 20_000_000)
    assert asm.feed(FRAME, 25_000_000) == [(FRAME, None, 20_000_000)]
    # but a stamp less than t3.5 after the last one continues the frame
    asm.feed(junk, 40_000_000)
    assert asm.feed(FRAME, 40_000_000 + LINE.t35_ns - 1) == []


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_gaps_decide_one_frame_void_or_two(data):
    """Idle times up to t1.5 (+ slack) keep the frame; longer ones void it; arrivals t3.5 apart split it."""
    slack = data.draw(st.sampled_from([0, 1_000_000]))
    asm = FrameAssembler(LINE, t15_slack_ns=slack)
    c = LINE.char_ns
    idle = data.draw(st.lists(st.integers(0, LINE.t15_ns + slack), min_size=7, max_size=7))
    k = data.draw(st.integers(0, 6))
    kind = data.draw(st.sampled_from(["ok", "void", "split"]))
    gaps = [c + i for i in idle]
    if kind == "void":
        gaps[k] = c + data.draw(st.integers(LINE.t15_ns + slack + 1, LINE.t35_ns - c - 1))
    elif kind == "split":
        gaps[k] = data.draw(st.integers(LINE.t35_ns, 10 * LINE.t35_ns))
    t = 0
    out = []
    for i, b in enumerate(FRAME):
        if i:
            t += gaps[i - 1]
        if (got := asm.poll(t)) is not None:
            out.append(got[:2])
        out += [got[:2] for got in asm.feed(bytes([b]), t)]
    out.append(asm.poll(t + LINE.t35_ns)[:2])
    if kind == "ok":
        assert out == [(FRAME, None)]
    elif kind == "void":
        assert out == [(FRAME, "t15")]
    else:
        assert out == [(FRAME[: k + 1], None), (FRAME[k + 1:], None)]


def test_an_overlong_frame_is_voided():
    asm = FrameAssembler(LINE)
    asm.feed(bytes(300), 0)
    assert asm.poll(LINE.t35_ns) == (bytes(300), "too_long", 0)


def test_a_late_reader_does_not_void_a_frame_sent_at_wire_speed():
    c = LINE.char_ns
    asm = FrameAssembler(LINE, t15_slack_ns=0)
    asm.feed(FRAME[:2], 0)
    # the next three bytes came at character time but we only woke 3 characters later
    asm.feed(FRAME[2:5], 3 * c)
    asm.feed(FRAME[5:], 6 * c)
    assert asm.poll(6 * c + LINE.t35_ns) == (FRAME, None, 6 * c)
    # one byte alone after the same wait had 2 characters of idle before it: a real gap
    asm.feed(FRAME[:2], 10 * c)
    asm.feed(FRAME[2:3], 13 * c)
    assert asm.poll(13 * c + LINE.t35_ns) == (FRAME[:3], "t15", 13 * c)


def test_parity_lengthens_the_character_and_with_it_the_frame_gaps():
    """8E1 (the S7's PARITY 2) has 11-bit characters: a gap that voids an 8N1 frame is inside t1.5 at 8E1.

    Checked at frame level, since this kernel's pseudo-terminals refuse even parity.
    """
    even = rtu_line.LineFormat(9600, "E", 1)
    assert even.char_bits == 11 == rtu_line.LineFormat(9600, "N", 2).char_bits
    assert even.char_ns == 11 * 10**9 // 9600 and even.t35_ns > LINE.t35_ns
    idle = (LINE.t15_ns + even.t15_ns) // 2  # beyond 8N1's t1.5, within 8E1's
    results = []
    for line in (LINE, even):
        asm = FrameAssembler(line, t15_slack_ns=0)
        end = feed_chars(asm, FRAME, 0, [line.char_ns] * 3 + [line.char_ns + idle] + [line.char_ns] * 3)
        results.append(asm.poll(end + line.t35_ns)[:2])
    assert results == [(FRAME, "t15"), (FRAME, None)]


def test_the_docs_timing_figure_is_drawn_from_the_assembler(tmp_path):
    from drive_sim import figures

    assert figures.main([str(tmp_path)]) == 0
    assert (tmp_path / "drive_rtu_timing.png").stat().st_size > 10_000


def test_the_reader_queue_gives_up_on_time_when_a_signal_handler_outlasts_the_timeout(tmp_path):
    """SIGINT while the server waits for bytes: its wait must still end (the stop is then seen).
    With CPython 3.11's SimpleQueue the wait never ended; `camdrum drive` then ignored Ctrl-C."""
    import subprocess
    import sys

    script = tmp_path / "wait.py"
    script.write_text(
        "import os, queue, signal, threading, time\n"
        "from drive_sim.server import ByteReader\n"
        "r, w = os.pipe()\n"
        "reader = ByteReader(r, time.monotonic_ns, threading.Event())\n"
        "signal.signal(signal.SIGUSR1, lambda *_: time.sleep(0.1))   # slower than the time left\n"
        "threading.Timer(0.02, os.kill, (os.getpid(), signal.SIGUSR1)).start()\n"
        "try:\n"
        "    reader.chunks.get(timeout=0.05)\n"
        "except queue.Empty:\n"
        "    print('gave up')\n")
    p = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=10,
                       cwd=Path(__file__).resolve().parents[2])
    assert p.stdout.strip() == "gave up", p.stderr
