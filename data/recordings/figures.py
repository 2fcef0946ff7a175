"""The figures of docs/discovery.md's real-recordings section, from the recordings here and two
`camdrum validate --json` reports.

    B=data/recordings/brfd_friction_damper
    camdrum validate $B/2Hz36lbtension0.5amplitude.csv --json b36.json
    camdrum validate $B/2Hz36lbtension0.5amplitude.csv $B/2Hz30lbtension0.5amplitude.csv --json both.json
    python data/recordings/figures.py b36.json both.json docs/img
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from discovery.conditions import find_sidecar  # noqa: E402
from discovery.io import read_recording  # noqa: E402
from discovery.signals import filtered_derivative  # noqa: E402

HERE = Path(__file__).resolve().parent
BRFD = HERE / "brfd_friction_damper" / "2Hz36lbtension0.5amplitude.csv"
BRFD_30 = HERE / "brfd_friction_damper" / "2Hz30lbtension0.5amplitude.csv"
LBF = 4.4482216


def brfd_signals(out: Path) -> Path:
    """Force against displacement and velocity at full stroke, and the band actuators' loads in time."""
    sidecar, _ = find_sidecar([BRFD])
    rec = read_recording(BRFD, sidecar=sidecar)
    t, x, f = rec.t, rec.channels["displacement"] * 1e3, rec.channels["force"] * 1e-3
    v = filtered_derivative(rec.t, rec.channels["displacement"], cutoff_hz=20.0) * 1e3
    a1, a2 = (rec.extra[f"Actuator {i} force (lbf)"] * LBF * 1e-3 for i in (1, 2))
    full = (t >= 1.15) & (t <= 2.55)
    r30 = read_recording(BRFD_30, sidecar=sidecar)
    fig, ax = plt.subplots(1, 3, figsize=(13, 4))
    ax[0].plot(x[full], f[full], lw=0.8, label="36 lb band tension")
    ax[0].plot(r30.channels["displacement"] * 1e3, r30.channels["force"] * 1e-3, lw=0.8, label="30 lb")
    ax[0].set(xlabel="displacement [mm]", ylabel="friction force [kN]", title="force–displacement (full stroke)")
    ax[0].legend(fontsize=8)
    ax[1].plot(v[full], f[full], lw=0.8)
    ax[1].set(xlabel="velocity [mm/s] (20 Hz filtered derivative)", title="force–velocity, 36 lb: a loop, not a curve")
    ax[2].plot(t, f, lw=0.8, label="friction force")
    ax[2].plot(t, a1, lw=0.8, label="actuator 1 load")
    ax[2].plot(t, a2, lw=0.8, label="actuator 2 load")
    ax[2].set(xlabel="time [s]", ylabel="force [kN]", title="36 lb: the band actuators carry the reaction")
    ax[2].legend(fontsize=8)
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout()
    path = out / "discovery_real_brfd_signals.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def brfd_candidates(report: Path, out: Path, name: str, title: str, split: str) -> Path:
    """Held-out RMSE of the baseline, every single candidate, the best pair and the best model with a channel."""
    rep = json.loads(report.read_text())
    rows = [("baseline: table of velocity", rep["baseline"]["rmse"])]
    named = [c for c in rep["candidates"] if c["effects"] and not any(e.startswith("channel:") for e in c["effects"])]
    singles = sorted((c for c in named if len(c["effects"]) == 1), key=lambda c: -c["heldout_rmse"])
    pairs = sorted((c for c in named if len(c["effects"]) == 2), key=lambda c: c["heldout_rmse"])
    rows += [(c["effects"][0], c["heldout_rmse"]) for c in singles]
    if pairs:
        rows.append(("+".join(pairs[0]["effects"]) + " (best pair)", pairs[0]["heldout_rmse"]))
    top = rep["findings"][0] if rep["findings"] else None
    if top and "channel:" in top["effect"]:
        base = [e for e in top["effects"] if not e.startswith("channel:")]
        rows.append(("+".join(base) + " + actuator 1 load as c, c·sign(v), c·v",
                     top["evidence"]["heldout_rmse_N"]))
    fig, ax = plt.subplots(figsize=(9, 0.45 * len(rows) + 1.2))
    ax.barh(range(len(rows)), [r[1] * 1e-3 for r in rows], color=["0.6"] + ["C0"] * (len(rows) - 1))
    ax.set_yticks(range(len(rows)), [r[0] for r in rows], fontsize=8)
    ax.invert_yaxis()
    ax.set(xlabel=f"held-out RMSE [kN] ({split})", title=title)
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    path = out / name
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv: list[str]) -> int:
    alone, both, out = Path(argv[0]), Path(argv[1]), Path(argv[2])
    out.mkdir(parents=True, exist_ok=True)
    made = [brfd_signals(out),
            brfd_candidates(alone, out, "discovery_real_brfd_candidates.png",
                            "BRFD, 2 Hz, 36 lb band tension: what cuts the held-out error",
                            "ten blocks of time, alternate blocks fitted"),
            brfd_candidates(both, out, "discovery_real_brfd_two_tensions.png",
                            "BRFD at 36 and 30 lb in one table: each file predicted from the other",
                            "one whole file held out at a time")]
    for p in made:
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
