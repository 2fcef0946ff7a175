"""Words and plots for a dyno analysis (`dyno.analyse`)."""
from __future__ import annotations

import textwrap
from pathlib import Path

from .channels import ChannelCheck
from .dyno import DynoReport, label
from .images import image_links, save_figure


def plots(result: DynoReport, out_dir: str | Path, prefix: str = "discovery_dyno") -> list[Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    models, data = result.models, result.data
    best = result.findings[0].key if result.findings else ()
    best_label = "\n".join(textwrap.wrap(result.findings[0].effect, 40)) if best else ""
    made = []

    # 1. held-out error of every candidate
    cands = sorted(result.candidates, key=lambda c: c["heldout_rmse"])[:25]
    fig, ax = plt.subplots(figsize=(8, 0.35 * len(cands) + 1.2))
    names = [textwrap.shorten(label(c["effects"]), 60, placeholder="…") or "baseline (table of v)" for c in cands]
    ax.barh(names, [c["heldout_rmse"] for c in cands], color=["C3" if not c["effects"] else "C0" for c in cands])
    ax.invert_yaxis()
    ax.set_xlabel("RMSE on held-out files / cycles [N]")
    ax.set_title("Damper dyno: candidate models scored on data not used for fitting", fontsize=9)
    fig.tight_layout()
    made.append(save_figure(fig, out_dir / f"{prefix}_candidates.png"))

    # 2. force loops: measured, baseline, best, for up to four files of different valving
    shown, seen = [], set()
    for d in data:
        if d.valving not in seen:
            shown.append(d)
            seen.add(d.valving)
    shown = shown[:4]
    fig, axes = plt.subplots(2, len(shown), figsize=(4.2 * len(shown), 7), squeeze=False)
    for j, d in enumerate(shown):
        sel = (d.cycle >= d.cycle.min() + 1) & (d.cycle <= d.cycle.min() + 2)
        base = models[()][d.valving].predict(d)
        ext = models[best][d.valving].predict(d) if best else base
        for i, xs in enumerate((d.v, d.x)):
            ax = axes[i, j]
            scale = 1e3
            ax.plot(xs[sel] * scale, d.force[sel], "k.", ms=2, label="measured")
            ax.plot(xs[sel] * scale, base[sel], "C3-", lw=1, label="baseline: table of v")
            if best:
                ax.plot(xs[sel] * scale, ext[sel], "C0-", lw=1, label=best_label)
            ax.set_xlabel("velocity [mm/s]" if i == 0 else "displacement [mm]")
            ax.set_ylabel("force [N]")
            ax.grid(alpha=0.3)
        axes[0, j].set_title(d.name.replace(".csv", ""), fontsize=8)
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    made.append(save_figure(fig, out_dir / f"{prefix}_loops.png"))

    # 3. residual over two cycles, baseline vs best
    fig, axes = plt.subplots(len(shown), 1, figsize=(9, 2.2 * len(shown)), squeeze=False)
    for j, d in enumerate(shown):
        sel = (d.cycle >= d.cycle.min() + 1) & (d.cycle <= d.cycle.min() + 2)
        ax = axes[j, 0]
        t = d.t[sel] - d.t[sel][0]
        ax.plot(t, (d.force - models[()][d.valving].predict(d))[sel], "C3", lw=1, label="baseline residual")
        if best:
            ax.plot(t, (d.force - models[best][d.valving].predict(d))[sel], "C0", lw=1, label="after " + best_label)
        ax2 = ax.twinx()
        ax2.plot(t, d.v[sel] * 1e3, "k:", lw=0.8)
        ax2.set_ylabel("v [mm/s]", fontsize=7)
        ax.set_ylabel("residual [N]")
        ax.set_title(d.name.replace(".csv", ""), fontsize=8)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("time in the cycle [s]")
    fig.tight_layout()
    made.append(save_figure(fig, out_dir / f"{prefix}_residual.png"))
    return made


def markdown(result: DynoReport, images: list[Path] | None = None, rel_to: Path | None = None) -> str:
    base = result.baseline
    lines = ["# Damper dyno: what a velocity-only table misses", "", "Files:", ""]
    for name in result.files:
        conds = ", ".join(f"{k} {v:g}" for k, v in result.conditions["per_file"].get(name, {}).items())
        lines.append(f"- `{name}`: setting `{result.settings[name]}`" + (f" ({conds})" if conds else "")
                     + f"; held out {result.held_out[name]}.")
    lines += ["", (f"Baseline (force = 36-point table of velocity, per setting): held-out RMSE "
                   f"**{base['rmse']:.1f} N**.")]
    if result.flipped_polarity:
        lines.append(f"Force polarity was inverted (power generated, not dissipated) in: "
                     f"{', '.join(result.flipped_polarity)}; those forces were negated.")
    lines += ["", "| model | held-out RMSE [N] | IC |", "|---|---|---|"]
    for c in sorted(result.candidates, key=lambda c: c["ic"]):
        lines.append(f"| {label(c['effects']) or 'baseline'} | {c['heldout_rmse']:.1f} | {c['ic']:.0f} |")
    lines.append("")
    if result.findings:
        f = result.findings[0]
        lines.append(f"Best by the information criterion: **{f.effect}**, held-out gain "
                     f"{100 * f.gain:.0f} % (RMSE {f.evidence['heldout_rmse_N']:.1f} N): "
                     f"{f.evidence['meaning']}.")
        lines += ["", "| parameter | value | ± 1σ |", "|---|---|---|"]
        for k, v in f.parameters.items():
            shown = f"{v:.4g}" if k not in f.stands_in else f"{v:.4g}: {f.stands_in[k]}"
            lines.append(f"| {k} | {shown} | {f.uncertainty[k]:.2g} |")
        lines += ["", f"Findings (every model that cut the held-out error), ordered {result.findings_order}:", "",
                  "| finding | held-out gain | ΔIC | parameters |", "|---|---|---|---|"]
        for x in result.findings:
            flag = " (some stand in for something else)" if x.stands_in else ""
            lines.append(f"| {x.effect} | {100 * x.gain:.0f} % | {x.evidence['delta_ic']:+.0f} | "
                         f"{x.evidence['n_params']}{flag} |")
    else:
        lines.append("No candidate improves on the baseline on held-out data.")
    lines += [""] + _channels(result.channels) + _conditions(result.conditions)
    lines.append(f"Verdict: **{result.verdict}** (force noise level {result.noise_N:.1f} N).")
    where = result.where
    if isinstance(where, dict):
        lines.append(f"What the best model leaves is {where['structure_left_over_noise']:.1f}× the noise level: "
                     f"{where['rms_near_reversal_N']:.1f} N RMS near velocity reversal (|v| < 20 % of max), "
                     f"{where['rms_elsewhere_N']:.1f} N elsewhere.")
    if images:
        lines += [""] + image_links(images, rel_to)
    return "\n".join(lines) + "\n"


def _channels(ch: ChannelCheck) -> list[str]:
    out = []
    for c, r in ch.checked.items():
        out.append(f"- channel `{c}`: r = {r.corr_with_residual:+.2f} with the residual, "
                   f"{r.corr_with_measured:+.2f} with the {ch.measured}; as c, c·sign(v), c·v on top of the best model "
                   f"{100 * r.heldout_gain:+.0f} % held out.")
    out += [f"- channel `{c}` not used: {why}." for c, why in ch.skipped.items()]
    if ch.note:
        out.append(f"\nNote: {ch.note}.")
    return ["Unused channels:", ""] + out + [""] if out else []


def _conditions(cond: dict) -> list[str]:
    out = []
    for c, r in cond["checked"].items():
        add = r["additive"]
        additive = f"{100 * add['heldout_gain']:+.0f} %." if isinstance(add, dict) else f"{add}."
        out.append(f"- condition `{c}`: table proportional to it {100 * r['proportional']['heldout_gain']:+.0f} % "
                   f"held out; as c, c·sign(v), c·v {additive}")
    out += [f"- condition `{c}` not tried: {why}." for c, why in cond["skipped"].items()]
    return ["Per-file test conditions, offered as constants per file:", ""] + out + [""] if out else []
