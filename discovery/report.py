"""The report of a suspension-run discovery: the typed report (SPEC §6), markdown in words, plots.

`validate_files` reads the run file and the recordings, runs `discover.discover` on each and
assembles one `RunReport`; `results.to_json` writes it as `camdrum validate --json` does.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from drive_sim.plant.config import load_run

from . import metrics as M
from .channels import ChannelCheck
from .discover import RunAnalysis, discover
from .effects import LIBRARY
from .fitting import Fit
from .images import image_links, save_figure
from .io import read_recording
from .problem import (
    Evaluation,
    Problem,
    drum_angle_deg,
    drum_arc_m,
    make_problem,
    revolutions,
)
from .results import OPTIONAL, PRIVATE
from .signals import filtered_derivative
from .terms import meaning
from .verdict import Verdict, gain


def characterise(pb: Problem, ev: Evaluation, mask: np.ndarray) -> dict:
    """Where the residual sits: drum angle, spectrum, time trend, correlation with candidate signals."""
    key = "travel" if "travel" in pb.meas else next(iter(pb.meas))
    r = (pb.meas[key] - ev.sim[key])[mask]
    t = pb.t[mask]
    angle = drum_angle_deg(pb, ev.offset_s)
    fc = M.velocity_cutoff_hz(pb.rate_hz)
    vel = filtered_derivative(pb.t, ev.aux["travel"], fc)
    signals = {"velocity_sign": np.sign(vel)[mask], "travel": ev.aux["travel"][mask],
               "velocity": vel[mask], "contact": ev.aux["contact"][mask], "time": t,
               "tire_force": ev.aux["tire_force"][mask]}
    drum_hz = 1.0 / pb.period_s if pb.period_s else 0.0
    out = {"channel": key, "spectrum": M.spectrum(r, pb.rate_hz, drum_hz), "correlation": M.correlations(r, signals),
           "time_trend": M.time_trend(t, r)}
    if angle is not None:
        out["by_drum_angle"] = M.by_angle(r, angle[mask])
    return out


def metrics_for(pb: Problem, ev: Evaluation, mask: np.ndarray) -> dict:
    rev = revolutions(pb, ev.offset_s)
    if pb.period_s is not None:
        circ = 2 * math.pi * pb.run.drum.radius_m
        at = drum_arc_m(pb, ev.offset_s)[mask] % circ
    out = {}
    for k in pb.meas:
        m, s = pb.meas[k][mask], ev.sim[k][mask]
        out[k] = M.fit_metrics(pb.t[mask], m, s, rev[mask])
        if pb.period_s is not None:
            out[k]["per_bump"] = M.per_bump(m, s, at, pb.run.cams, circ, after_m=0.3 * circ / max(len(pb.run.cams), 1))
    return out



def _params(f: Fit, free: list[str]) -> tuple[dict, dict]:
    """The candidate's own parameters, without the run file's free ones (short names; data terms keep theirs)."""
    def short(k: str) -> str:
        if k.startswith("effects.data_terms.terms."):
            return "data:" + k[len("effects.data_terms.terms."):]
        if k.startswith("forces.") and k.endswith(".gain_N"):
            return "gain_N@" + k.split(".")[1]
        return k.split(".")[-1]
    vals = {short(k): v for k, v in f.values.items() if k not in free}
    std = {short(k): f.std.get(k, float("nan")) for k in f.values if k not in free}
    return vals, std


def _free(f: Fit, free: list[str]) -> dict:
    return {k: v for k, v in f.values.items() if k in free}


def _meaning(effects) -> str:
    return " / ".join(LIBRARY[e].meaning if e in LIBRARY else meaning(e.split(":", 1)[1] if
                      e.startswith("data:") else e) for e in effects)


@dataclass
class RunFinding:
    """One finding per SPEC §6: effect, parameters (SI), gain on held-out data, evidence."""

    effect: str
    effects: list[str]
    forms: dict[str, str]
    parameters: dict[str, float]
    uncertainty: dict[str, float]
    assumed: dict[str, float]
    gain: float
    evidence: dict
    file: str | None = field(default=None, metadata=OPTIONAL)
    """the recording it was found in (in the run's merged list of findings)"""


def finding(f: Fit, base: Fit, sigma: float, free: list[str], tested: dict | None = None) -> RunFinding:
    """`tested`: the held-out evidence (`discover.evidence`) against the model the finding was compared with."""
    vals, std = _params(f, free)
    tested = tested or {}
    return RunFinding(
        f.name, list(f.effects), dict(f.forms), vals, std,
        {k.split(".")[-1]: v for k, v in f.fixed.items() if not isinstance(v, (dict, str))},
        gain(f.test_cost, base.test_cost),
        {"heldout_rmse_before": base.test_rmse, "heldout_rmse_after": f.test_rmse, "delta_ic": f.ic - base.ic,
         "n_params": f.n_params, "structure_left_over_noise": M.structure(f.test_cost, sigma) / sigma,
         "meaning": _meaning(f.effects), "compared_with": tested.get("over"), "z": tested.get("z"),
         "share_of_structure": tested.get("share_of_structure"), "confidence": tested.get("confidence")})


@dataclass
class FileReport:
    """One recording's report: alignment, baseline, every candidate, the findings and the verdict."""

    path: str
    verdict: Verdict
    seconds: float
    alignment: dict
    noise_scaled: float
    baseline: dict = field(metadata=PRIVATE)
    """written under the run's `baseline.per_file`"""
    candidates: list[dict]
    findings: list[RunFinding]
    channels: ChannelCheck | None
    extension: dict[str, dict] | None
    after: dict | None = field(default=None, metadata=OPTIONAL)
    """the best finding's metrics and residual"""
    where: dict | None = field(default=None, metadata=OPTIONAL)
    """where the unexplained remainder sits"""
    problem: Problem | None = field(default=None, metadata=PRIVATE)
    analysis: RunAnalysis | None = field(default=None, metadata=PRIVATE)


def file_report(pb: Problem, res: RunAnalysis) -> FileReport:
    base = res.baseline_fit
    rev = revolutions(pb, base.offset_s)
    test = pb.test
    free = list(getattr(pb.run, "free", []) or [])
    if pb.period_s is not None:
        alignment = {"offset_s": base.offset_s, "lead_in_s": pb.lead_s,
                     "drum_phase_deg": math.degrees(((pb.lead_s + base.offset_s) * pb.run.drum.speed_kmh / 3.6
                                                     / pb.run.drum.radius_m) % (2 * math.pi)),
                     "rate_hz": pb.rate_hz, "revolutions": int(np.unique(rev).size), "fitted_on_s": pb.split_s,
                     "held_out": f"revolutions after the first {pb.split_s / pb.period_s:.0f} (fitted on those)"}
    else:
        alignment = {"offset_s": 0.0, "rate_hz": pb.rate_hz, "base_column": pb.run.base.column,
                     "block_s": pb.block_s,
                     "held_out": f"alternate blocks of {pb.block_s:.2f} s (the others fitted), after a burn-in"}
    sigma = res.noise_scaled
    out = FileReport(
        pb.path, res.verdict, res.time_s, alignment, sigma,
        {"rmse": base.test_rmse.get("travel", next(iter(base.test_rmse.values()))),
         "rmse_by_channel": base.test_rmse, "free_parameters": _free(base, free),
         "metrics": metrics_for(pb, base.evaluation, test), "residual": characterise(pb, base.evaluation, test)},
        [{"effects": list(f.effects), "forms": dict(f.forms), "heldout_cost": f.test_cost, "ic": f.ic,
          "gain": gain(f.test_cost, base.test_cost), "parameters": _params(f, free)[0],
          "at_bound": list(f.at_bound), "seconds": f.seconds} for f in res.fits],
        [finding(f, base, sigma, free, res.evidence.get(f.name)) for f in res.ranked], res.channels, res.extension,
        problem=pb, analysis=res)
    best = res.best_partial
    if best is not None:
        out.after = {"model": best.name, "metrics": metrics_for(pb, best.evaluation, test),
                     "residual": characterise(pb, best.evaluation, test)}
    if res.verdict is Verdict.UNEXPLAINED:
        ref = best if best is not None else base
        ch = (out.after if best is not None else out.baseline)["residual"]  # characterise(ref), made above
        out.where = {
            "frequency_hz": ch["spectrum"]["dominant_hz"],
            "drum_orders": ch["spectrum"]["dominant_orders"],
            "time_trend": ch["time_trend"],
            "structure_over_noise": M.structure(ref.test_cost, sigma) / sigma,
            "baseline_structure_over_noise": M.structure(base.test_cost, sigma) / sigma,
            "remainder_after": ref.name or "baseline",
            "best_partial_candidate": best.name if best is not None else None,
            "best_partial_gain": gain(best.test_cost, base.test_cost) if best is not None else 0.0,
        }
        if "by_drum_angle" in ch:
            out.where["drum_angle_deg"] = ch["by_drum_angle"]["worst_deg"]
            out.where["share_in_worst_quarter_of_angles"] = ch["by_drum_angle"]["share_in_worst_quarter"]
    return out


FINDINGS_ORDER = ("held-out gain, largest first, over all files; each file's own findings are ranked by the "
                  "information criterion (the held-out error with a charge per parameter)")


@dataclass
class RunReport:
    """The report on a run's recordings: what `camdrum validate --run` writes (`results.to_json`)."""

    kind: str = field(default="run", init=False)
    run: str = ""
    verdict: Verdict = Verdict.NONE
    findings: list[RunFinding] = field(default_factory=list)
    """every file's findings, held-out gain largest first"""
    findings_order: str = FINDINGS_ORDER
    baseline: dict = field(default_factory=dict)
    files: list[FileReport] = field(default_factory=list)


def assemble(reports: list[tuple[Problem, RunAnalysis]], run_path: str) -> RunReport:
    files = [file_report(pb, res) for pb, res in reports]
    verdicts = {f.verdict for f in files}
    verdict = (Verdict.UNEXPLAINED if Verdict.UNEXPLAINED in verdicts else
               Verdict.EXPLAINED if Verdict.EXPLAINED in verdicts else Verdict.NONE)
    findings = sorted([replace(f0, file=f.path) for f in files for f0 in f.findings], key=lambda x: -x.gain)
    base_rmse = float(np.sqrt(np.mean([f.baseline["rmse"] ** 2 for f in files])))
    return RunReport(str(run_path), verdict, findings,
                     baseline={"rmse": base_rmse, "per_file": {f.path: f.baseline for f in files}}, files=files)


def validate_files(paths: list[str], run_path: str, progress=None, sim_dt_s: float | None = None) -> RunReport:
    """Read the run and the recordings; discover on each; one report per file plus the overall verdict."""
    run = load_run(run_path)
    reports = []
    for p in paths:
        pb = make_problem(read_recording(p, kind="run"), run, sim_dt_s)
        reports.append((pb, discover(pb, progress)))
    return assemble(reports, run_path)


# --- plots ------------------------------------------------------------------------

def plots(result: RunReport, out_dir: str | Path, prefix: str = "") -> list[Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    made = []
    for f in result.files:
        pb, res = f.problem, f.analysis
        stem = prefix + Path(pb.path).stem.replace(":", "_")
        base = res.baseline_fit
        best = res.best_partial
        key = "travel" if "travel" in pb.meas else next(iter(pb.meas))
        rev = revolutions(pb, base.offset_s)
        sel = (rev >= rev.min() + 1) & (rev <= rev.min() + 2)
        if not sel.any():
            sel = np.ones_like(rev, bool)
        t = pb.t[sel]
        fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
        axes[0].plot(t, pb.meas[key][sel] * 1e3, "k.", ms=1.5, label="measured")
        axes[0].plot(t, base.evaluation.sim[key][sel] * 1e3, "C3", lw=1, label="baseline (run file)")
        if best is not None:
            axes[0].plot(t, best.evaluation.sim[key][sel] * 1e3, "C0", lw=1, label="with " + "+".join(best.effects))
        axes[0].set_ylabel(f"{key} [mm]")
        axes[0].legend(fontsize=8)
        axes[0].set_title(f"{Path(pb.path).name}: verdict {res.verdict}", fontsize=9)
        axes[1].plot(t, (pb.meas[key] - base.evaluation.sim[key])[sel] * 1e3, "C3", lw=0.8, label="residual, baseline")
        if best is not None:
            axes[1].plot(t, (pb.meas[key] - best.evaluation.sim[key])[sel] * 1e3, "C0", lw=0.8, label="residual, after")
        axes[1].set_ylabel("residual [mm]")
        axes[1].set_xlabel("recording time [s]")
        axes[1].legend(fontsize=8)
        for ax in axes:
            ax.grid(alpha=0.3)
        fig.tight_layout()
        made.append(save_figure(fig, out_dir / f"{stem}_overlay.png"))

        ch = f.baseline["residual"]
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.4))
        if "by_drum_angle" in ch:
            rms = np.array(ch["by_drum_angle"]["rms"]) * 1e3
            centres = (np.arange(rms.size) + 0.5) * ch["by_drum_angle"]["bin_deg"]
            axes[0].bar(centres, rms, width=ch["by_drum_angle"]["bin_deg"] * 0.9, color="C3", label="baseline")
            if f.after is not None:
                rms2 = np.array(f.after["residual"]["by_drum_angle"]["rms"]) * 1e3
                axes[0].bar(centres, rms2, width=ch["by_drum_angle"]["bin_deg"] * 0.5, color="C0", label="after")
            axes[0].set_xlabel("drum angle [deg]")
        else:  # a base-excited run: the residual against the base height
            col = pb.columns[pb.run.base.column]
            axes[0].plot(col * 1e3, (pb.meas[key] - base.evaluation.sim[key]) * 1e3, "C3.", ms=1, label="baseline")
            if best is not None:
                axes[0].plot(col * 1e3, (pb.meas[key] - best.evaluation.sim[key]) * 1e3, "C0.", ms=1, label="after")
            axes[0].set_xlabel(f"{pb.run.base.column} [mm]")
        axes[0].set_ylabel("residual [mm]")
        axes[0].legend(fontsize=8)
        r = (pb.meas[key] - base.evaluation.sim[key])
        fr = np.fft.rfftfreq(r.size, 1 / pb.rate_hz)
        axes[1].semilogy(fr[1:], np.abs(np.fft.rfft(r - r.mean()))[1:] + 1e-12, "C3", lw=0.8, label="baseline")
        if best is not None:
            r2 = pb.meas[key] - best.evaluation.sim[key]
            axes[1].semilogy(fr[1:], np.abs(np.fft.rfft(r2 - r2.mean()))[1:] + 1e-12, "C0", lw=0.8, label="after")
        axes[1].set_xlim(0, min(100.0, pb.rate_hz / 2))
        axes[1].set_xlabel("frequency [Hz]")
        axes[1].set_ylabel("|FFT| of residual")
        axes[1].legend(fontsize=8)
        fig.tight_layout()
        made.append(save_figure(fig, out_dir / f"{stem}_residual.png"))
    return made


# --- words ------------------------------------------------------------------------

def markdown(result: RunReport, images: list[Path] | None = None, rel_to: Path | None = None) -> str:
    lines = ["# Validation report", "", f"Run file: `{result.run}`. Overall verdict: **{result.verdict}**.", ""]
    for f in result.files:
        b = f.baseline
        m = b["metrics"]
        lines.append(f"## {Path(f.path).name}")
        al = f.alignment
        if "drum_phase_deg" in al:
            lines.append(f"Aligned at offset {al['offset_s']:.4f} s (drum phase {al['drum_phase_deg']:.1f}° at the first "
                         f"sample), {al['revolutions']} revolutions at {al['rate_hz']:.0f} Hz; scored on the "
                         f"{al['held_out']}.")
        else:
            lines.append(f"Base-excited by column `{al['base_column']}` at {al['rate_hz']:.0f} Hz; scored on "
                         f"{al['held_out']}.")
        lines.append("")
        lines += ["| channel | RMSE [mm] | NRMSE | velocity RMSE [mm/s] | peak RMSE [mm] |", "|---|---|---|---|---|"]
        for ch, mm in m.items():
            lines.append(f"| {ch} | {1e3 * mm['rmse']:.2f} | {mm['nrmse']:.3f} | {1e3 * mm['velocity_rmse']:.1f} | "
                         f"{1e3 * mm['peak_rmse']:.2f} |")
        first = next(iter(m.values()))
        hi, lo = first["peak_high_bias"], first["peak_low_bias"]
        lines.append("")
        lines.append(f"The baseline's per-revolution maxima are {1e3 * abs(hi):.2f} mm "
                     f"{'too high' if hi > 0 else 'too low'} and its minima {1e3 * abs(lo):.2f} mm "
                     f"{'too high' if lo > 0 else 'too low'} on average ({next(iter(m))}).")
        if "per_bump" in first:
            lines.append("")
            lines.append("Per bump (baseline RMSE): " + ", ".join(
                f"cam {p['cam']} ({1e3 * p['height_m']:.0f} mm) {1e3 * p['rmse']:.2f} mm" for p in first["per_bump"]) + ".")
        ch = b["residual"]
        corr = ", ".join(f"{k} {v:+.2f}" for k, v in ch["correlation"].items())
        at = (f"largest at drum angles {', '.join(f'{a:.0f}°' for a in ch['by_drum_angle']['worst_deg'])}; "
              if "by_drum_angle" in ch else "")
        lines.append(f"Residual: {at}dominant frequencies {', '.join(f'{x:.1f} Hz' for x in ch['spectrum']['dominant_hz'])}; "
                     f"correlation with {corr}.")
        lines.append("")
        if f.verdict is Verdict.NONE:
            lines.append("The baseline fits to the noise level: nothing to explain.")
        elif f.verdict is Verdict.EXPLAINED:
            fd = f.findings[0]
            params = ", ".join(f"{k} = {v:.4g} ± {fd.uncertainty[k]:.2g}" for k, v in fd.parameters.items())
            form = "".join(f", {k} in its {v} form" for k, v in fd.forms.items())
            lines.append(f"**What the simulation got wrong, and why:** {fd.evidence['meaning']} "
                         f"(`{fd.effect}`{form}). Fitted where it was not held out: {params or 'no parameter'}"
                         + (f" (assumed {fd.assumed})" if fd.assumed else "") + ". "
                         f"On the held-out part the RMSE falls by {100 * fd.gain:.0f} % "
                         f"(information criterion {fd.evidence['delta_ic']:+.0f}); what is left is "
                         f"{fd.evidence['structure_left_over_noise']:.2f}× the noise level in structure."
                         + (f" Confidence {100 * fd.evidence['confidence']:.0f} % (held-out block bootstrap "
                            f"against {fd.evidence['compared_with']})." if fd.evidence.get("confidence") is not None
                            else ""))
            if len(f.findings) > 1:
                lines.append("Alternatives that fit nearly as well: " +
                             ", ".join(f"`{x.effect}` ({100 * x.gain:.0f} %)" for x in f.findings[1:]) + ".")
        else:
            w = f.where
            lines.append(f"**Unexplained.** The baseline leaves structure {w['baseline_structure_over_noise']:.1f}× "
                         f"the noise level; after `{w['remainder_after']}` "
                         f"{w['structure_over_noise']:.1f}× remains. "
                         + (f"It sits at drum angles {', '.join(f'{a:.0f}°' for a in w['drum_angle_deg'])}, " if
                            "drum_angle_deg" in w else "It sits ")
                         + f"at {', '.join(f'{x:.1f} Hz' for x in w['frequency_hz'])}"
                         + (f" (drum orders {', '.join(f'{o:.1f}' for o in w['drum_orders'])})" if
                            "drum_angle_deg" in w else "")
                         + f"; RMS trend over time {100 * w['time_trend']:+.0f} %.")
            if f.findings:
                lines.append("")
                lines.append("Findings that account for part of it (held-out gain each; ranked by the information "
                             "criterion, which charges for parameters, best first):")
                lines.append("")
                for fd in f.findings:
                    params = ", ".join(f"{k} = {v:.4g}" for k, v in fd.parameters.items())
                    lines.append(f"- `{fd.effect}`: {100 * fd.gain:.0f} % — {fd.evidence['meaning']}"
                                 + (f" ({params})" if params else ""))
        chs = f.channels
        if chs is not None and chs.strongest:
            c = chs.checked[chs.strongest]
            lines.append("")
            lines.append(f"Unused channels: the strongest against the held-out residual is `{chs.strongest}` "
                         f"(r = {c.corr_with_residual:+.2f}); used as a force between the masses it "
                         f"would cut the held-out error by {100 * c.heldout_gain:.0f} %. A channel that "
                         "responds to the motion (an accelerometer, a load cell in the load path) may be its "
                         "consequence rather than its cause.")
        for ext in (f.extension or {}).values():
            if ext and ext.get("terms"):
                lines.append("")
                lines.append("Data-driven terms proposed by sparse regression and fitted: " + ", ".join(
                    f"`{k}` = {v:.4g}" for k, v in ext["terms"].items())
                    + f" ({100 * ext['heldout_gain']:+.0f} % held out on top of {ext['on_top_of']}).")
        lines.append("")
    lines += image_links(images or [], rel_to)
    return "\n".join(lines) + "\n"
