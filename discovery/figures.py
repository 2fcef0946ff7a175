"""Regenerate the figures of docs/discovery.md.

    python -m discovery.figures [docs/img] [--shared ../shared] [--bench-cases CASES.json]

The dyno figures come from the real recordings in `<shared>/data/damper_dyno/` (skipped with
a note when they are not there); the suspension-run figures from a kernel-made hidden bump
stop, an unlisted obstacle and the independent suite's rigid-ring enveloping case; with
`--bench-cases` (the file `camdrum bench discovery --cases-out` writes) a chart of the
independent suite per class.
"""
from __future__ import annotations

import argparse
import glob
import json
import sys
from pathlib import Path

import numpy as np

from drive_sim.plant.config import RunConfig

from . import dyno, dyno_report
from .discover import discover
from .images import save_figure
from .problem import make_problem
from .report import assemble, plots
from .synthetic import make_case


def _runs(out: Path) -> list[Path]:
    # the independent simulator is loaded only for its figures
    from .truth.suite import independent_suite, make_independent

    made = []
    for stem, case in (("bump_stop", make_case("bump_stop", 1012, duration_s=10.0, rate_hz=1000.0)),
                       ("obstacle", make_case("unlisted_obstacle", 1027, duration_s=10.0, rate_hz=1000.0))):
        pb = make_problem(case.recording(), RunConfig.model_validate(case.run))
        res = discover(pb)
        pb.path = stem
        made += plots(assemble([(pb, res)], "synthetic"), out, prefix="discovery_run_")
        print(f"{stem}: {res.verdict} {[f.name for f in res.ranked[:2]]} truth {case.truth}", file=sys.stderr)
    spec, seed = next((s, n) for s, n in independent_suite() if s.name == "ring enveloping")
    case = make_independent(spec, seed)
    pb = make_problem(case.recording(), RunConfig.model_validate(case.run))
    res = discover(pb)
    pb.path = "ring"
    made += plots(assemble([(pb, res)], "independent"), out, prefix="discovery_run_")
    made.append(_effective_road(case, res.ranked[0], out))
    return made


def _effective_road(case, best, out: Path) -> Path:
    """The truth's rigid ring against the fitted generic road filter, over the first cam."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from drive_sim.plant.road import effective_road

    from .truth.model import ring_envelope

    radius = case.run["drum"]["radius_m"]
    circ = 2 * np.pi * radius
    cams = np.array([[c["s0_m"], c["length_m"], c["height_m"]] for c in case.run["cams"]])
    plain = effective_road(cams, circ, 0.0, 0.0)
    s = np.arange(plain.shape[0]) * circ / plain.shape[0]
    truth = ring_envelope(s, plain[:, 0], case.truth["hidden"]["ring_enveloping"]["radius_m"])
    truth -= truth.min()
    rho = best.values["effects.tire_enveloping.ring_radius_m"]
    ell = best.values["effects.tire_enveloping.footprint_m"]
    fitted = effective_road(cams, circ, rho, ell)
    c0 = case.run["cams"][0]
    sel = (s > c0["s0_m"] - 0.4) & (s < c0["s0_m"] + c0["length_m"] + 0.4)
    fig, ax = plt.subplots(figsize=(8, 3.2))
    ax.plot(s[sel], plain[sel, 0] * 1e3, "k", lw=1, label="cam (run file)")
    ax.plot(s[sel], truth[sel] * 1e3, "C3", lw=1.5,
            label=f"truth: rigid ring R = {case.truth['hidden']['ring_enveloping']['radius_m']:.2f} m")
    ax.plot(s[sel], fitted[sel, 0] * 1e3, "C0--", lw=1.5, label=f"fitted: ring ρ = {rho:.2f} m, footprint ℓ = {ell:.2f} m")
    ax.set_xlabel("drum arc [m]")
    ax.set_ylabel("road height felt [mm]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, out / "discovery_run_ring_road.png")


def _dyno(out: Path, shared: Path) -> list[Path]:
    paths = sorted(glob.glob(str(shared / "data" / "damper_dyno" / "*.csv")))
    if not paths:
        print(f"no dyno recordings under {shared}: dyno figures left as they are", file=sys.stderr)
        return []
    res = dyno.analyse(paths)
    best = res.findings[0]
    print(f"dyno: baseline {res.baseline['rmse']:.2f} N, best {best.effect} "
          f"{best.evidence['heldout_rmse_N']:.2f} N, gain {best.gain:.3f}", file=sys.stderr)
    return dyno_report.plots(res, out)


def _per_class(out: Path, cases_json: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = json.loads(cases_json.read_text())["independent"]
    fig, ax = plt.subplots(figsize=(10, 0.32 * len(rows) + 1.0))
    names = [f"{r['case']} ({r['rate_hz']:.0f} Hz)" for r in rows]
    ax.barh(names, [r["cpu_seconds"] for r in rows], color=["C0" if r["correct"] else "C3" for r in rows])
    for i, r in enumerate(rows):
        ax.text(r["cpu_seconds"], i, f"  {r['found'] or r['verdict']}", va="center", fontsize=7)
    ax.set_xlim(0, 2.2 * max(r["cpu_seconds"] for r in rows))  # room for the labels
    ax.invert_yaxis()
    ax.set_xlabel("CPU seconds (blue: named right, red: wrong); the label is the top finding")
    ax.set_title("Independent suite: hidden effects in other forms than the candidates'", fontsize=9)
    fig.tight_layout()
    return save_figure(fig, out / "discovery_independent.png")


def _shared() -> str:
    repo = Path(__file__).resolve().parents[1]
    return str(next((q / "shared" for q in repo.parents if (q / "shared" / "data").is_dir()), repo.parent / "shared"))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m discovery.figures", description=__doc__.split("\n\n")[0])
    p.add_argument("out", nargs="?", default="docs/img")
    p.add_argument("--shared", default=_shared(), help="the shared directory (default: the nearest ../shared)")
    p.add_argument("--bench-cases", help="the JSON of `camdrum bench discovery --cases-out`")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    made = _dyno(out, Path(args.shared)) + _runs(out)
    if args.bench_cases:
        made.append(_per_class(out, Path(args.bench_cases)))
    for m in made:
        print(m)
    return 0


if __name__ == "__main__":
    sys.exit(main())
