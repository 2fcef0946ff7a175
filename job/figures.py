"""Regenerate the figure of docs/program.md: network 22's run pulse, from real runs in virtual time.

    python -m job.figures [docs/img]
"""
from __future__ import annotations

import sys
from pathlib import Path

from job.session import build_session
from networks.program_file import TestProgram

SIGNALS = ("Start_Button", "Run_Pulse", "Stop_Count_Limit", "Count_Reset_Request", "Program_Active")


def _press(s, tag: str, scans: int = 10) -> None:
    s.cpu.queue_write(tag, True)
    for _ in range(scans):
        s.step()
    s.cpu.queue_write(tag, False)
    s.step()


def _record(s, scans: int) -> tuple[list[float], dict[str, list[bool]], list[int]]:
    """Press Start and record the signals of each scan, from two scans before the press."""
    t0 = s.cpu.now_ns
    times, rows, rotations = [], {k: [] for k in SIGNALS}, []
    for k in range(scans):
        if k == 2:
            s.cpu.queue_write("Start_Button", True)
        if k == 22:
            s.cpu.queue_write("Start_Button", False)
        s.step()
        times.append((s.cpu.now_ns - s.cpu.clock.cycle_ns - t0) / 1e6 - 20)
        for name in SIGNALS:
            rows[name].append(bool(s.cpu.read(name)))
        rotations.append(s.cpu.read("Rotations_Since_Reset"))
    return times, rows, rotations


def run_pulse_cases() -> dict[str, tuple]:
    """The two cases the pulse meets: a restart at the limit, and a limit reached inside the pulse."""
    program = TestProgram(name="pulse", steps=[{"speed_kmh": 45, "rotations": 6}])
    cases = {}
    s = build_session(program, plant="standin", actions=[])
    s.start()
    for tag in ("Init_Button", "Program_Button", "Start_Button"):
        _press(s, tag)
        s.run_for(0.2)
    s.run_for(10)  # complete, and stopped: the count-limit trigger stands
    cases["restart with the limit reached: the reset lands a scan later"] = _record(s, 70)
    s = build_session(program, plant="standin", actions=[])
    s.start()
    for tag in ("Init_Button", "Program_Button", "Start_Button"):
        _press(s, tag)
        s.run_for(0.2)
    while s.cpu.read("Rotations_Since_Reset") < 5:
        s.step()
    _press(s, "Stop_Button")
    cases["stopped one rotation short, started again: the limit falls inside the pulse"] = _record(s, 70)
    return cases


def draw_run_pulse(path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = run_pulse_cases()
    fig, axes = plt.subplots(1, len(cases), figsize=(11, 3.6), sharey=True)
    for ax, (title, (times, rows, rotations)) in zip(axes, cases.items()):
        for i, name in enumerate(SIGNALS):
            level = [len(SIGNALS) - 1 - i + 0.7 * v for v in rows[name]]
            ax.step(times, level, where="post", lw=1.6)
        ax.axvspan(0, 500, color="0.92", zorder=0)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("time since the start press [ms] (shaded: the 500 ms pulse)")
        ax.text(times[-1], -0.6, f"rotations {rotations[0]} → {rotations[-1]}", ha="right", fontsize=8)
    axes[0].set_yticks([len(SIGNALS) - 1 - i + 0.35 for i in range(len(SIGNALS))], SIGNALS)
    axes[0].set_ylim(-0.8, len(SIGNALS))
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def main(argv: list[str]) -> int:
    out = Path(argv[0] if argv else "docs/img")
    out.mkdir(parents=True, exist_ok=True)
    print(draw_run_pulse(out / "program_run_pulse.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
