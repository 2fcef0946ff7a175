"""The model beyond the library (suspension runs): data-driven terms and unused channels.

Where the best named model still leaves structure, a sparse regression proposes new
terms. A term enters the model where it acts physically: a force between the masses
(products of travel x, its rate v and sign(v), and |v|·v: the kernel's `data_terms`),
a road height that turns with the drum (drum-angle harmonics: a runout is order 1), or
a measured column of the recording acting as a force (`channel:<column>`).

The travel does not depend linearly on a force term, but for a small one it does: one
simulation per term, with the term switched on at a small probe value, gives its
sensitivity column d_i = ∂y/∂c_i (the change of every measured channel per unit of
coefficient). The residual of the best model is regressed on these columns by STLSQ
(`sparse.select`), fitted on the fitted samples and kept on the held-out ones; the terms
it keeps are then fitted in full (nonlinear, `fitting.fit`) on top of the best model,
and the result counts only if it cuts the held-out error by `verdict.MIN_GAIN` more.

Every unused column is also checked alone (`channels.check`): its correlation with the
held-out residual and the held-out gain of using it as a force input.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drive_sim.plant.config import DATA_TERM_NAMES, ForceInput

from . import channels
from .channels import ChannelCheck
from .effects import Observed, Param
from .fitting import Fit, fit, space
from .problem import Problem, evaluate
from .sparse import select
from .verdict import MIN_GAIN, gain

PROBE_FORCE = 0.02
"""Probe size of a force term: this fraction of the static tire load N_eq, as the term's RMS force."""
PROBE_HEIGHT_M = 1e-4
"""Probe size of a drum-angle harmonic [m]."""
TERMS = tuple(n for n in DATA_TERM_NAMES if n != "sign(v)")
"""The force terms offered: the kernel's, without sign(v) alone, which is `coulomb_friction` (the
same tanh(v/5 mm/s)): a named cause is named by the library, not found again as a data term."""
DRUM_ORDERS = (1, 2, 3)
MAX_TERMS = 3


def _stack(pb, sims: dict[str, np.ndarray]) -> np.ndarray:
    return np.concatenate([sims[k] / pb.scale[k] for k in pb.meas])


def _phi(name: str, x: np.ndarray, v: np.ndarray, v_eps: float = 0.005) -> np.ndarray:
    sg = np.tanh(v / v_eps)
    av = v * sg
    return {"x": x, "v": v, "sign(v)": sg, "x*sign(v)": x * sg, "x*v": x * v, "x^2": x * x, "x^3": x ** 3,
            "|v|*v": av * v, "x*|v|": x * av, "|v|": av}[name]


def _entries(pb, columns: list[str]) -> list[tuple[str, str, float]]:
    """(entry, run-file path, probe value) of every offered term (a channel's path is its entry)."""
    cur = pb.meas.get("travel")
    x = cur if cur is not None else np.zeros_like(pb.t)
    v = np.gradient(x, pb.t)
    n_eq = pb.run.rig.static_tire_load_N()
    out = []
    for name in TERMS:
        rms = float(np.sqrt(np.mean(_phi(name, x, v) ** 2))) or 1.0
        out.append((f"data:{name}", f"effects.data_terms.terms.{name}", PROBE_FORCE * n_eq / rms))
    if pb.period_s is not None:
        for k in DRUM_ORDERS:
            out.append((f"data:drum_order:{k}", f"effects.road_harmonics.c{k}_m", PROBE_HEIGHT_M))
            out.append((f"data:drum_order:{k}", f"effects.road_harmonics.s{k}_m", PROBE_HEIGHT_M))
    for c in columns:
        col = pb.columns[c]
        rms = float(np.sqrt(np.mean(col ** 2))) or 1.0
        out.append((f"channel:{c}", f"channel:{c}", PROBE_FORCE * n_eq / rms))
    return out


def usable_channels(pb: Problem) -> tuple[list[str], dict[str, str]]:
    """Unused columns worth checking, and those left out with the reason."""
    return channels.usable([{c: pb.columns[c] for c in pb.unused}], [pb.meas])


def sensitivities(pb: Problem, current: Fit, obs: Observed, entries) -> np.ndarray:
    """Columns ∂y/∂c of the stacked, scaled channels for each entry, around the `current` fit."""
    run0 = space(pb, current.effects, obs, None, current.values, current.forms)[2]({})
    y0 = _stack(pb, current.evaluation.sim)
    cols = []
    for entry, path, eps in entries:
        if entry.startswith("channel:"):
            col = entry[len("channel:"):]
            run = run0.model_copy(update={"forces": [*run0.forces, ForceInput(column=col, gain_N=eps)]})
        else:
            run = run0.with_values({path: eps})
        ev = evaluate(pb, run, current.offset_s)
        cols.append((_stack(pb, ev.sim) - y0) / eps)
    return np.column_stack(cols) if cols else np.zeros((y0.size, 0))


def _masks(pb) -> tuple[np.ndarray, np.ndarray]:
    k = len(pb.meas)
    return np.tile(pb.train, k), np.tile(pb.test, k)


CONSEQUENCE = "an accelerometer, a load cell in the load path"
"""Channels of a run that respond to the motion rather than drive it."""


def channel_check(pb: Problem, current: Fit, obs: Observed, D: np.ndarray | None = None,
                  entries=None) -> ChannelCheck:
    """Every unused column against the held-out residual of `current`: correlation, and the gain of
    using it as a force, from its sensitivity column (`D`, `entries`: those `extend` already made)."""
    keep, skipped = usable_channels(pb)
    key = next(iter(pb.meas))
    if not keep:
        return ChannelCheck(key, skipped=skipped)
    if D is None:
        entries = [e for e in _entries(pb, keep) if e[0].startswith("channel:")]
        D = sensitivities(pb, current, obs, entries)
    y = np.concatenate([(pb.meas[k] - current.evaluation.sim[k]) / pb.scale[k] for k in pb.meas])
    tr, te = _masks(pb)
    base = float(np.sqrt(np.mean(y[te] ** 2)))
    column = {entry: j for j, (entry, _, _) in enumerate(entries)}

    def gain_of(c: str) -> tuple[float, list[str]]:
        d = D[:, column[f"channel:{c}"]]
        den = float(d[tr] @ d[tr])
        a = float(d[tr] @ y[tr]) / den if den > 0 else 0.0
        return gain(float(np.sqrt(np.mean((y[te] - a * d[te]) ** 2))), base), [f"channel:{c}"]

    residual = (pb.meas[key] - current.evaluation.sim[key])[pb.test]
    return channels.check(keep, skipped, lambda c: pb.columns[c][pb.test], residual, key, pb.meas[key][pb.test],
                          gain_of, CONSEQUENCE)


@dataclass
class Extension:
    """What `extend` proposed on top of a model: the fit of the kept terms (None: none kept), the
    step's report, and the channel check against the same model."""

    fit: Fit | None
    report: dict
    channels: ChannelCheck


def extend(pb: Problem, current: Fit, obs: Observed, max_nfev: int = 30) -> Extension:
    """Propose terms by STLSQ over the sensitivities, fit the kept ones in full; check the channels too."""
    keep, _ = usable_channels(pb)
    entries = _entries(pb, keep)
    D = sensitivities(pb, current, obs, entries)
    y = np.concatenate([(pb.meas[k] - current.evaluation.sim[k]) / pb.scale[k] for k in pb.meas])
    tr, te = _masks(pb)
    sp = select(D, y, tr, te, min_gain=MIN_GAIN, max_terms=MAX_TERMS)
    checked = channel_check(pb, current, obs, D, entries)
    chosen: dict[str, list[tuple[str, float, float]]] = {}
    for j in sp.support:
        entry, path, eps = entries[j]
        chosen.setdefault(entry, []).append((path, float(sp.coef[j]), eps))
    report = {"library": [e for e, _, _ in entries], "linear_support": list(chosen),
              "linear_heldout_gain": sp.gain,
              "path": [{"terms": sorted({entries[j][0] for j in s}), "heldout_cost": c} for s, c in sp.path]}
    if not chosen:
        return Extension(None, report, checked)
    hints = {}
    n_forces = len(pb.run.forces) + sum(1 for e in current.effects if e.startswith("channel:"))
    for entry, parts in chosen.items():
        est = {p: c for p, c, _ in parts}
        eps = parts[0][2]
        if entry.startswith("channel:"):
            paths = [f"forces.{n_forces}.gain_N"]
            est = {paths[0]: parts[0][1]}
            n_forces += 1
        elif entry.startswith("data:drum_order:"):
            k = entry.rsplit(":", 1)[1]
            paths = [f"effects.road_harmonics.c{k}_m", f"effects.road_harmonics.s{k}_m"]
        else:
            paths = [parts[0][0]]
        for p in paths:
            c = est.get(p, 0.0)
            half = max(3.0 * abs(c), 30.0 * eps)
            hints[p] = Param(p, "", c - half, c + half, c)
    f = fit(pb, tuple(chosen), obs, max_nfev, hints=hints, held=current)
    report["terms"] = {k: v for k, v in f.values.items() if k not in current.values}
    report["on_top_of"] = current.name or "baseline"
    report["heldout_gain"] = gain(f.test_cost, current.test_cost)
    return Extension(f, report, checked)
