"""Suspension-run discovery: align, fit the baseline, fit every candidate effect, extend, decide.

The steps, in order (each is one function below):

1. `problem.make_problem`: the recording on a uniform grid of its own rate, the run file
   and the split into fitted and held-out samples (see `problem`).
2. `problem.align`: coarse drum offset by FFT cross-correlation, refined later by least squares.
3. `fitting.fit`: scipy least_squares over the run's `free` parameters, the candidate's and the
   offset, on the fitted samples only; then the RMSE on the held-out samples and an
   information criterion n·ln(MSE) + k·ln(n).
4. `discover`: every candidate of the library is fitted, in each of its forms (nothing is
   screened out); then the best with every other as a pair, pairs of the strongest, and a
   third effect on top of a best pair, each counted only on a significant held-out gain
   (`heldout_z`); then data-driven terms (`extend`) on the baseline and on top of the best,
   and the check of unused channels. The verdict is `none`, `explained` or `unexplained`,
   with every model that cuts the held-out error significantly as a finding (the rules and
   thresholds are `verdict`'s).

Only the plant integrates (`drive_sim.plant.simulate`); a candidate is the run with its
effect switched on in the run's own `effects` block (or a force input added).
"""
from __future__ import annotations

import itertools
import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .blas import one_blas_thread
from .channels import ChannelCheck
from .effects import LIBRARY
from .extend import channel_check, extend
from .fitting import Fit, fit, noise_level
from .problem import Problem
from . import verdict as V
from .verdict import (
    Verdict,
    cuts,
    decide,
    fits_noise,
    leaves_noise,
)

NOMINAL = ("tire_damping",)
"""Candidates that only re-fit a parameter the run file states (the tire's damping): not a cause
unless they change the answer (the model without them does not explain the recording, with them it does)."""
BOOTSTRAP_BLOCKS, BOOTSTRAP_DRAWS = 20, 500
"""Held-out samples cut into this many contiguous blocks, resampled this many times for a finding's confidence."""
PAIR_POOL = 3
"""Besides the best single with every other, pairs are formed among this many best singles."""
DRUM_ONLY = ("speed_error", "tire_enveloping", "frame_coupling")
"""Effects of the drum and its cams: not candidates on a base-excited rig."""


def candidates_for(pb: Problem) -> list[str]:
    """Every library effect that applies to this run: a base-excited rig has no drum, and a run
    file's area or volume tire already wraps the bump (enveloping is then the model, not a candidate)."""
    return [e for e in LIBRARY if not (pb.is_base and e in DRUM_ONLY)
            and not (e == "tire_enveloping" and pb.run.rig.tire.model != "point")]


def heldout_z(pb: Problem, better: Fit, worse: Fit, sigma: float) -> tuple[float, float]:
    """Is `better` really better than `worse` on the held-out samples? (z, ΔMSE) in scaled units.

    δ = sim_better − sim_worse is noise-free; if it is what the data want, the worse model's
    held-out residual r contains it: z = ⟨r, δ⟩ / (σ·|δ|) against white noise of the estimated
    std σ, inflated by the better residual's lag-1 correlation (coloured noise or structure
    left makes fewer independent samples). ΔMSE is the held-out mean-square gain.
    """
    r_w, r_b = [], []
    for k in pb.meas:
        r_w.append(((pb.meas[k] - worse.evaluation.sim[k]) / pb.scale[k])[pb.test])
        r_b.append(((pb.meas[k] - better.evaluation.sim[k]) / pb.scale[k])[pb.test])
    r_w, r_b = np.concatenate(r_w), np.concatenate(r_b)
    delta = r_w - r_b
    norm = float(np.sqrt(delta @ delta))
    if norm == 0.0:
        return 0.0, 0.0
    rho = float(np.corrcoef(r_b[:-1], r_b[1:])[0, 1]) if r_b.size > 3 and np.std(r_b) > 0 else 0.0
    rho = min(max(rho, 0.0), 0.99)
    z = float(r_w @ delta) / (sigma * norm * math.sqrt((1 + rho) / (1 - rho)))
    return z, float(np.mean(r_w**2) - np.mean(r_b**2))


def evidence(pb: Problem, better: Fit, worse: Fit, sigma: float, seed: int = 0) -> dict:
    """The held-out evidence that `better` is more than `worse`: z and ΔMSE (`heldout_z`), the share
    of `worse`'s structure (held-out MSE beyond the noise variance) it removes, and a confidence: the
    share of block-bootstrap resamples of the held-out samples in which it still removes at least
    `verdict.SECOND_SHARE` of that structure (`verdict.MIN_GAIN` of the RMSE when `worse` is the baseline)."""
    z, dmse = heldout_z(pb, better, worse, sigma)
    r_w = np.concatenate([((pb.meas[k] - worse.evaluation.sim[k]) / pb.scale[k])[pb.test] for k in pb.meas])
    r_b = np.concatenate([((pb.meas[k] - better.evaluation.sim[k]) / pb.scale[k])[pb.test] for k in pb.meas])
    excess = float(np.mean(r_w**2)) - sigma**2
    share = dmse / excess if excess > 0 else 0.0
    blocks = np.array_split(np.arange(r_w.size), BOOTSTRAP_BLOCKS)
    sw = np.array([np.sum(r_w[b] ** 2) for b in blocks])
    sb = np.array([np.sum(r_b[b] ** 2) for b in blocks])
    nb = np.array([b.size for b in blocks], float)
    pick = np.random.default_rng(seed).integers(0, len(blocks), (BOOTSTRAP_DRAWS, len(blocks)))
    mw, mb = sw[pick].sum(1) / nb[pick].sum(1), sb[pick].sum(1) / nb[pick].sum(1)
    if worse.effects:
        ok = (mw - mb) >= V.SECOND_SHARE * np.maximum(mw - sigma**2, 0.0)
    else:
        ok = np.sqrt(mb) < (1.0 - V.MIN_GAIN) * np.sqrt(mw)
    return {"over": worse.name or "baseline", "z": z, "delta_mse_over_noise_var": dmse / sigma**2,
            "share_of_structure": share, "confidence": float(np.mean(ok & (mw > mb)))}


@dataclass
class RunAnalysis:
    """What `discover` found on one recording; `ranked` are the findings, best (lowest IC) first."""

    path: str
    noise_scaled: float
    """noise std of the scaled, stacked held-out residual"""
    baseline_fit: Fit
    verdict: Verdict
    fits: list[Fit] = field(default_factory=list)
    """every candidate fitted beyond the baseline, in the order tried"""
    ranked: list[Fit] = field(default_factory=list)
    best: Fit | None = None
    """the best finding when it explains the discrepancy"""
    best_partial: Fit | None = None
    """the best finding, explaining or not"""
    channels: ChannelCheck | None = None
    extension: dict[str, dict] | None = None
    """the data-driven step's report per model it was tried on (`on_baseline`, `on_best_single`, `on_best`)"""
    time_s: float = 0.0
    tests: list[dict] = field(default_factory=list)
    """every combination tested against the model it would join: its `evidence` and whether it was accepted"""
    evidence: dict[str, dict] = field(default_factory=dict)
    """each finding's evidence (by name) against the model it was compared with"""


@one_blas_thread
def discover(pb: Problem, progress: Callable[[str], None] | None = None, candidates=None,
             max_nfev: int = 30, extend_model: bool = True) -> RunAnalysis:
    """The whole analysis of one recording (see the module docstring)."""
    say = progress or (lambda m: None)
    t_start = _time.perf_counter()
    obs = pb.observed()
    held_desc = (f"fitted on the first {pb.split_s / pb.period_s:.0f} revolutions" if pb.period_s else
                 f"alternate {pb.block_s:.2f} s blocks fitted and held out")
    span = f"{pb.t[-1] / pb.period_s:.1f} revolutions" if pb.period_s else f"{pb.t[-1]:.1f} s, base-excited"
    say(f"{pb.path}: baseline ({span} at {pb.rate_hz:.0f} Hz, {held_desc})")
    base = fit(pb, (), obs, max_nfev)
    sigma = noise_level(pb, base.evaluation, pb.test)
    result = RunAnalysis(pb.path, sigma, base, Verdict.NONE)
    if fits_noise(base.test_cost, sigma):
        result.time_s = _time.perf_counter() - t_start
        return result

    def changes_answer(f: Fit, over: Fit) -> bool:
        """A nominal re-fit among f's new effects counts only if f explains what `over` does not."""
        if not any(e in NOMINAL for e in f.effects if e not in over.effects):
            return True
        return leaves_noise(f.test_cost, sigma) and not leaves_noise(over.test_cost, sigma)

    def counts(f: Fit) -> bool:
        """A single: cuts the baseline's held-out error by the minimum gain, lowers the IC, no parameter on a
        bound; a nominal re-fit only where it changes the answer."""
        ok = cuts(f.test_cost, base.test_cost) and f.ic < base.ic and not f.at_bound and changes_answer(f, base)
        if ok:
            result.evidence[f.name] = evidence(pb, f, base, sigma)
        return ok

    def adds(f: Fit, over: Fit) -> bool:
        """A pair (triple, data terms) over the model it joins: significant beyond noise (z), worth a parameter
        (ΔMSE), and beyond what that model already explains (a share of the structure it leaves)."""
        ev = evidence(pb, f, over, sigma)
        ok = (not f.at_bound and f.ic < over.ic and ev["z"] >= V.SECOND_Z
              and ev["delta_mse_over_noise_var"] >= V.SECOND_MSE and ev["share_of_structure"] >= V.SECOND_SHARE
              and changes_answer(f, over))
        result.tests.append({"model": f.name, **ev, "accepted": ok})
        if ok:
            result.evidence[f.name] = ev
        return ok

    def done(f: Fit) -> bool:
        return leaves_noise(f.test_cost, sigma)

    fits: list[Fit] = []

    def trial(effects: tuple[str, ...], label: str, start=None, forms=None) -> Fit:
        say(f"{pb.path}: {label}")
        # every candidate contains the baseline: ending above its fitted-sample cost is a failed fit
        f = fit(pb, effects, obs, max_nfev, start=start, forms=forms, floor=base.train_cost)
        fits.append(f)
        return f

    # 1. every single candidate, in every form (nothing is screened out)
    names = list(candidates or candidates_for(pb))
    single: dict[str, Fit] = {}
    for i, e in enumerate(names):
        for form in [None, *LIBRARY[e].forms]:
            f = trial((e,), f"fitting {e}{f' ({form} form)' if form else ''} ({i + 1}/{len(names)})",
                      forms={e: form} if form else None)
            if e not in single or f.ic < single[e].ic:
                single[e] = f
    counted = sorted((f for f in single.values() if counts(f)), key=lambda f: f.ic)

    def combo(members: list[Fit], label: str) -> Fit:
        start = {k: v for m in members for k, v in m.values.items()}
        forms = {k: v for m in members for k, v in m.forms.items()}
        return trial(tuple(e for m in members for e in m.effects), label, start=start, forms=forms)

    # 2. a second effect: the best single with every other candidate (what remains after the best
    #    may be a smaller effect that alone never counted), and pairs among the strongest singles
    pairs: list[Fit] = []
    if counted:
        best1 = counted[0]
        tried = set()
        partners = [single[e] for e in names if e != best1.effects[0]]
        pool = [(a, b) for a, b in itertools.combinations(counted[:PAIR_POOL], 2) if best1 not in (a, b)]
        for a, b in [(best1, p) for p in partners] + pool:
            key = frozenset(a.effects + b.effects)
            if key in tried:
                continue
            tried.add(key)
            f = combo([a, b], f"pair {a.name}+{b.name}")
            if adds(f, a) and adds(f, b):  # each member earns its place beside the other
                pairs.append(f)
    pairs.sort(key=lambda f: f.ic)
    # 3. a third, on top of the best pair where that pair is the best model so far
    triples: list[Fit] = []
    if pairs and pairs[0].ic < counted[0].ic:
        top = pairs[0]
        for e in names:
            if e in top.effects:
                continue
            f = combo([top, single[e]], f"triple {top.name}+{e}")
            if adds(f, top):
                triples.append(f)
    ranked = sorted(counted + pairs + triples, key=lambda f: f.ic)
    current = ranked[0] if ranked else None
    if extend_model:
        # 4. beyond the library: data-driven terms on the baseline alone (a cause out of the library,
        #    a drum runout, must not be left to a combination of library effects that mimics part of
        #    it; such a term set counts only where it beats the best named model by the minimum gain), on top
        #    of the best single (what a second library effect would only approximate, a viscous part
        #    beside a friction, may be a plain term) and on top of the best named model
        result.extension = {}
        tops = [("on_baseline", base)]
        if counted and not done(counted[0]):
            tops.append(("on_best_single", counted[0]))
        if current is not None and current is not tops[-1][1] and not done(current):
            tops.append(("on_best", current))
        for where, top in tops:
            label = f"on top of {top.name}" if top is not base else "on the baseline"
            say(f"{pb.path}: data-driven terms and unused channels {label}")
            ext = extend(pb, top, obs, max_nfev)
            result.extension[where] = ext.report
            result.channels = ext.channels
            f = ext.fit
            if f is None:
                continue
            fits.append(f)
            if top is base:
                ref = current or base
                ok = counts(f) and cuts(f.test_cost, ref.test_cost) and f.ic < ref.ic
            else:
                ok = adds(f, top) and cuts(f.test_cost, top.test_cost)
            if ok:
                ranked = sorted(ranked + [f], key=lambda f: f.ic)
        if current is not None and len(tops) == 1:  # the channels against the best model's residual
            result.channels = channel_check(pb, current, obs)
    best = ranked[0] if ranked else None
    result.fits, result.ranked, result.best_partial = fits, ranked, best
    result.verdict = decide(base.test_cost, best.test_cost if best is not None else None, sigma)
    result.best = best if result.verdict is Verdict.EXPLAINED else None
    result.time_s = _time.perf_counter() - t_start
    return result
