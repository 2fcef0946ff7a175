"""Regenerate the figure of docs/drive.md: RTU receive timing, drawn from `FrameAssembler` itself.

    python -m drive_sim.figures [docs/img]
"""
from __future__ import annotations

import sys
from pathlib import Path

from drive_sim.rtu import read_request
from drive_sim.server import FrameAssembler
from plc.rtu_line import LineFormat

LINE = LineFormat(9600)
MS = 1e6


def _chars(ax, y: float, stamps_ns: list[int], labels: list[str], color: str) -> None:
    """One bar per character, ending at its arrival stamp (the stop bit's end)."""
    for t, label in zip(stamps_ns, labels):
        ax.barh(y, LINE.char_ns / MS, left=(t - LINE.char_ns) / MS, height=0.5, color=color, edgecolor="k")
        ax.text((t - LINE.char_ns / 2) / MS, y, label, ha="center", va="center", fontsize=7)
        ax.plot([t / MS], [y + 0.32], "kv", ms=3)


def _idle_panel(ax) -> None:
    frame = read_request(1, 0x0400, 1)
    labels = [f"{b:02x}" for b in frame]
    for y, idle_ms in ((1.0, 0.6), (0.0, 1.7)):
        asm, stamps, t = FrameAssembler(LINE, t15_slack_ns=0), [], 0
        for i, b in enumerate(frame):
            t += LINE.char_ns + (round(idle_ms * MS) if i == 3 else 0)
            asm.feed(bytes([b]), t)
            stamps.append(t)
        voided = asm.poll(t + LINE.t35_ns).voided
        _chars(ax, y, stamps, labels, "tab:red" if voided else "tab:green")
        gap_from, gap_to = stamps[2] / MS, (stamps[3] - LINE.char_ns) / MS
        ax.annotate("", (gap_from, y - 0.38), (gap_to, y - 0.38), arrowprops={"arrowstyle": "<->"})
        ax.text((gap_from + gap_to) / 2, y - 0.55, f"idle {idle_ms} ms", ha="center", va="top", fontsize=7)
        ax.text(stamps[-1] / MS + 0.4, y, ("voided: idle > t1.5 = 1.5625 ms" if voided else
                                           "kept: idle ≤ t1.5 (arrivals 1.64 ms apart)"), va="center", fontsize=8)
    ax.set_yticks([])
    ax.set_xlim(-0.5, 20)
    ax.set_ylim(-0.9, 1.6)
    ax.set_title("t1.5 is measured on the idle time between characters (9600 Bd 8N1, slack 0)", fontsize=9)


def _arrival_panel(ax) -> None:
    junk, frame = bytes.fromhex("ff0055"), read_request(1, 0x0400, 1)
    asm = FrameAssembler(LINE, t15_slack_ns=0)
    t_junk, t_frame = 1 * round(MS), 7 * round(MS)  # two pty writes, one stamp each
    asm.feed(junk, t_junk)
    [closed] = asm.feed(frame, t_frame)  # the serving loop was late: this read is the first news
    second = asm.poll(t_frame + LINE.t35_ns)
    for t, data, color in ((t_junk, junk, "tab:gray"), (t_frame, frame, "tab:green")):
        ax.barh(1.0, 0.25, left=t / MS - 0.25, height=0.5, color=color, edgecolor="k")
        ax.plot([t / MS], [1.32], "kv", ms=3)
        ax.text(t / MS, 1.45, f"{data.hex(' ')}\n(one read, one stamp)", ha="center", fontsize=7)
    for f, y in ((closed, 0.2), (second, -0.4)):
        ax.barh(y, LINE.t35_ns / MS, left=f.end_ns / MS, height=0.3, color="tab:blue", alpha=0.4)
        ax.text((f.end_ns + LINE.t35_ns) / MS + 0.2, y,
                f"frame {f.data.hex(' ')} ends at {f.end_ns / MS:.0f} ms + t3.5", va="center", fontsize=7)
    ax.axvline(12.5, color="tab:red", ls="--")
    ax.text(12.6, 1.45, "the serving loop gets here late:\nboth reads wait in the queue", fontsize=7,
            color="tab:red", va="top")
    ax.set_yticks([])
    ax.set_xlim(-0.5, 20)
    ax.set_ylim(-0.8, 1.9)
    ax.set_xlabel("time [ms]")
    ax.set_title("frames are closed by the arrival stamp of their last byte, not by when the loop looks", fontsize=9)


def main(argv: list[str]) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(argv[0] if argv else "docs/img")
    out.mkdir(parents=True, exist_ok=True)
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 4.6))
    _idle_panel(a)
    _arrival_panel(b)
    fig.tight_layout()
    fig.savefig(out / "drive_rtu_timing.png", dpi=110)
    plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
