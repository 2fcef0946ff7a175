"""Fitting a candidate to a suspension run: its parameter space, the least-squares fit, the noise.

`fit` runs scipy least_squares over the run's `free` parameters, the candidate's and the
drum offset, on the fitted samples only; then it scores the held-out samples (RMSE, and an
information criterion n·ln(MSE) + k·ln(n)). `space` gives a candidate's parameters and the
run for a set of values: library effects (`effects.py`) and data-driven terms alike.
"""
from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from drive_sim.plant.config import ForceInput

from . import metrics as M
from .effects import LIBRARY, Observed, Param
from .problem import (
    Evaluation,
    Problem,
    align,
    evaluate,
    needs_inputs,
    sim_channels,
    simulate_run,
)
from .signals import rmse


@dataclass
class Fit:
    effects: tuple[str, ...]
    values: dict[str, float]
    """fitted free + effect parameters (dotted paths)"""
    std: dict[str, float]
    offset_s: float
    test_rmse: dict[str, float]
    test_cost: float
    """held-out RMS of the scaled, stacked residual"""
    n_params: int
    ic: float
    fixed: dict[str, object]
    evaluation: Evaluation | None = None
    seconds: float = 0.0
    at_bound: tuple[str, ...] = ()
    """effect parameters that ended on a bound of their range: the effect wants to be something else"""
    forms: dict[str, str] = field(default_factory=dict)
    """effects fitted in another form than their default (effect id -> form name)"""
    train_cost: float = math.inf
    """fitted-sample RMS of the scaled, stacked residual"""

    @property
    def name(self) -> str:
        return "+".join(self.effects)


def _to_u(p: Param, x: float) -> float:
    if p.log:
        return (math.log(x) - math.log(p.lo)) / (math.log(p.hi) - math.log(p.lo))
    return (x - p.lo) / (p.hi - p.lo)


def _from_u(p: Param, u: float) -> float:
    if p.log:
        return math.exp(math.log(p.lo) + u * (math.log(p.hi) - math.log(p.lo)))
    return p.lo + u * (p.hi - p.lo)


def free_params(pb: Problem) -> list[Param]:
    """The run file's `free` parameters, searched from 1/4 to 4 times the run file's value."""
    out = []
    for path in getattr(pb.run, "free", []) or []:
        v = float(pb.run.get_value(path))
        if v > 0:
            out.append(Param(path, "", v / 4, v * 4, v, log=True))
        elif v < 0:
            out.append(Param(path, "", v * 4, v / 4, v))
        else:
            out.append(Param(path, "", -1.0, 1.0, v))
    return out


def space(pb: Problem, effects: tuple[str, ...], obs: Observed, hints: dict[str, Param] | None = None,
           held: dict[str, float] | None = None, forms: dict[str, str] | None = None):
    """Free + effect parameters of a candidate, its fixed values, and the run for a set of values.

    Entries of `effects` are library ids (in the form `forms` names, else their default), or
    data-driven terms (`data:<term>`, `data:drum_order:k`, `channel:<column>`) whose parameters
    come in `hints` (their search ranges, from the linear estimate). `held` values are kept as
    they are (an earlier fit's), not searched.
    """
    fixed: dict[str, object] = dict(held or {})
    params: list[Param] = [p for p in free_params(pb) if p.path not in fixed]
    expanders = []
    base_run = pb.run
    hints = hints or {}
    for e in effects:
        if e in LIBRARY:
            f, ps = LIBRARY[e].form_space(obs, (forms or {}).get(e))
            fixed.update({k: v for k, v in f.items() if k not in fixed})
            params += [p for p in ps if p.path not in fixed]
            if LIBRARY[e].expand is not None:
                expanders.append(LIBRARY[e].expand)
            continue
        if e.startswith("channel:"):
            col = e[len("channel:"):]
            base_run = base_run.model_copy(update={"forces": [*base_run.forces, ForceInput(column=col, gain_N=0.0)]})
        params += [hints[path] for path in term_paths(e, base_run) if path not in fixed]

    def run_with(vals: dict[str, float]):
        vals = {**fixed, **vals}
        for ex in expanders:
            vals = ex(vals, base_run)
        return base_run.with_values(vals) if vals else base_run

    return params, fixed, run_with


def term_paths(entry: str, run) -> list[str]:
    """Run-file paths of a data-driven entry's coefficients."""
    if entry.startswith("data:drum_order:"):
        k = int(entry.rsplit(":", 1)[1])
        return [f"effects.road_harmonics.c{k}_m", f"effects.road_harmonics.s{k}_m"]
    if entry.startswith("data:"):
        return [f"effects.data_terms.terms.{entry[5:]}"]
    if entry.startswith("channel:"):
        col = entry[len("channel:"):]
        i = max(j for j, f in enumerate(run.forces) if f.column == col)
        return [f"forces.{i}.gain_N"]
    raise ValueError(f"unknown candidate {entry!r}")


def fit(pb: Problem, effects: tuple[str, ...], obs: Observed, max_nfev: int = 30,
        hints: dict[str, Param] | None = None, held: Fit | None = None,
        start: dict[str, float] | None = None, forms: dict[str, str] | None = None,
        floor: float | None = None) -> Fit:
    """Fit a candidate (its parameters, the run's free ones, the drum offset) on the fitted samples.

    With `held`, that fit's values and offset stay as they were and only the new entries'
    parameters are searched (the data-driven step on top of the best model). `start` gives
    starting values (a pair starts where its members' single fits ended); `forms` picks
    effects' other forms (`Effect.forms`).

    Each simulation serves every drum offset: the offset only moves the sample times, so its
    Jacobian column is the simulated signal's own rate, not one more simulation; the other
    columns are forward differences, one simulation each, from the simulation already made at
    the current point.

    `floor`: the fitted-sample RMS a model that contains the baseline must reach (the baseline's
    own). A fit that ends above it has failed (a local minimum, not a worse model): it is started
    again from the quarter and three-quarter points of every parameter's range (`RESTARTS`), and
    the lowest fitted-sample cost is kept; the held-out samples play no part in the choice.
    """
    t0 = _time.perf_counter()
    held_vals = dict(held.values) if held is not None else None
    all_effects = tuple(held.effects) + tuple(effects) if held is not None else tuple(effects)
    forms = {**(held.forms if held is not None else {}), **(forms or {})}
    params, fixed, run_with = space(pb, all_effects, obs, hints, held_vals, forms)

    init_vals = {p.path: _inside(p, (start or {}).get(p.path, p.init)) for p in params}
    run0 = run_with(init_vals)
    train, test = pb.train, pb.test
    t_train = pb.fit_upto_s
    use_offset = pb.period_s is not None and held is None
    if pb.period_s is None:
        off = 0.0
    elif held is not None:
        off = held.offset_s
    else:
        # each candidate aligns afresh: an effect may move the response in time (enveloping, lag, speed)
        off, _ = align(pb, run0, t_train)
    half = 2.0 / pb.rate_hz + (0.05 if "speed_error" in all_effects else 0.02) * (pb.period_s or 0.0)
    off_lo, off_hi = off - half, off + half
    keys = list(pb.meas)
    n_rows = int(train.sum()) * len(keys)
    # measured force inputs move with the offset: then the offset needs its own simulation too
    offset_moves_inputs = use_offset and needs_inputs(run0)

    def unpack(u: np.ndarray) -> tuple[dict[str, float], float]:
        vals = {p.path: _from_u(p, float(x)) for p, x in zip(params, u)}
        return vals, (off_lo + float(u[-1]) * (off_hi - off_lo) if use_offset else off)

    sims: dict[tuple, object] = {}

    def simulated(vals: dict[str, float], offset: float, upto: float | None):
        key = (tuple(vals.values()), offset if offset_moves_inputs else None, upto)
        if key not in sims:
            if len(sims) > 2 * len(params) + 4:
                sims.clear()
            run = run_with(vals)
            sims[key] = simulate_run(run, pb.sim_duration(off_hi, upto), pb.sim_dt_s,
                                     pb.inputs(offset) if needs_inputs(run) else None)
        return sims[key]

    def residual(vals, offset, mask, upto=None) -> tuple[np.ndarray, Evaluation, object]:
        res = simulated(vals, offset, upto)
        ev = evaluate(pb, None, offset, sim=res)
        r = np.concatenate([(pb.meas[k][mask] - ev.sim[k][mask]) / pb.scale[k] for k in keys])
        return r, ev, res

    rejected = np.full(n_rows, 1e3)

    def fun(u):
        vals, offset = unpack(u)
        try:
            r = residual(vals, offset, train, t_train)[0]
        except ValueError:  # a value the run file rejects: push the solver back
            return rejected
        return r if _sane(r) else rejected  # a simulation that blew up: likewise

    def jac(u):
        vals, offset = unpack(u)
        try:
            r0, _, res = residual(vals, offset, train, t_train)
        except ValueError:
            return np.zeros((n_rows, u.size))
        if not _sane(r0):
            return np.zeros((n_rows, u.size))
        J = np.empty((n_rows, u.size))
        for i in range(len(params)):
            h = FD_STEP if u[i] + FD_STEP <= 1.0 else -FD_STEP
            uu = u.copy()
            uu[i] += h
            J[:, i] = (fun(uu) - r0) / h
        if use_offset:
            if offset_moves_inputs:
                uu = u.copy()
                h = FD_STEP if u[-1] + FD_STEP <= 1.0 else -FD_STEP
                uu[-1] += h
                J[:, -1] = (fun(uu) - r0) / h
            else:
                ts = pb.lead_s + offset + pb.t
                st = np.asarray(res.t)
                chans = sim_channels(res)
                with np.errstate(invalid="ignore", over="ignore"):  # a simulation diverging after the window
                    col = np.concatenate([-np.interp(ts, st, np.gradient(chans[k], st))[train] / pb.scale[k]
                                          for k in keys]) * (off_hi - off_lo)
                J[:, -1] = np.where(np.isfinite(col), col, 0.0)
        return J

    u0 = [_to_u(p, init_vals[p.path]) for p in params] + ([(off - off_lo) / (off_hi - off_lo)] if use_offset else [])
    u0 = np.clip(np.array(u0), 1e-6, 1 - 1e-6)

    if u0.size:
        sol = least_squares(fun, u0, jac=jac, bounds=(0.0, 1.0), x_scale=1.0, max_nfev=max_nfev,
                            xtol=FIT_XTOL, ftol=FIT_FTOL)
        n_p = len(params)
        for q in RESTARTS if floor is not None and n_p else ():
            if rmse(sol.fun) <= floor * (1 + 1e-6):
                break
            u1 = u0.copy()
            u1[:n_p] = q
            again = least_squares(fun, u1, jac=jac, bounds=(0.0, 1.0), x_scale=1.0, max_nfev=max_nfev,
                                  xtol=FIT_XTOL, ftol=FIT_FTOL)
            if again.cost < sol.cost:
                sol = again
        x, r_train, J = sol.x, sol.fun, sol.jac
    else:
        x, r_train, J = u0, fun(u0), np.zeros((n_rows, 0))
    vals, offset = unpack(x)
    r_test, ev, _ = residual(vals, offset, test)
    # Jacobian uncertainty: cov = s²·(JᵀJ)⁻¹ in u-space, mapped by the local derivative of each parameter
    std = {}
    dof = max(r_train.size - J.shape[1], 1)
    s2 = float(r_train @ r_train) / dof
    cov = np.linalg.pinv(J.T @ J) * s2 if J.shape[1] else np.zeros((0, 0))
    for i, p in enumerate(params):
        h = 1e-6
        dxdu = (_from_u(p, min(x[i] + h, 1.0)) - _from_u(p, max(x[i] - h, 0.0))) / (
            min(x[i] + h, 1.0) - max(x[i] - h, 0.0))
        std[p.path] = float(abs(dxdu) * math.sqrt(max(cov[i, i], 0.0)))
    if held is not None:
        std = {**held.std, **std}
        vals = {**held_vals, **vals}
    n = r_test.size
    k = len(params) + (held.n_params if held is not None else 0)
    if _sane(r_test):
        test_cost = rmse(r_test)
        ic = n * math.log(max(test_cost**2, 1e-300)) + k * math.log(n)
        per = {key: rmse(pb.meas[key][test], ev.sim[key][test]) for key in keys}
    else:  # the simulation blew up beyond the fitted part: this candidate predicts nothing
        test_cost = ic = math.inf
        per = {key: math.inf for key in keys}
    free = set(getattr(pb.run, "free", []) or [])
    pinned = tuple(p.path for p, u in zip(params, x)
                   if p.path not in free and ((u < 2e-3 and not p.nested) or u > 1 - 2e-3))
    if held is not None:
        pinned = held.at_bound + pinned
    return Fit(all_effects, vals, std, offset, per, test_cost, k, ic,
               {k2: v for k2, v in fixed.items() if held_vals is None or k2 not in held_vals}, ev,
               _time.perf_counter() - t0, pinned, forms, rmse(r_train))


RESTARTS = (0.25, 0.75)
"""Starting points, in every parameter's [0, 1] search space, of a fit that failed (see `fit`'s `floor`)."""
FD_STEP = 1e-3
"""Forward-difference step of the Jacobian, in the parameters' [0, 1] search space."""
FIT_XTOL, FIT_FTOL = 1e-4, 1e-5
"""least_squares stops when a step moves the [0, 1] parameters less than this, or the cost changes
relatively less than this: far below the uncertainty of any parameter a recording gives."""


def _sane(r: np.ndarray) -> bool:
    """A residual of a simulation that stayed bounded (scaled residuals of any real fit are O(1–100))."""
    return bool(np.all(np.isfinite(r)) and np.max(np.abs(r), initial=0.0) < 1e6)


def _inside(p: Param, x: float) -> float:
    """A starting value strictly inside a parameter's range."""
    span = p.hi - p.lo
    return min(max(float(x), p.lo + 1e-6 * span), p.hi - 1e-6 * span)


def noise_level(pb: Problem, ev: Evaluation, mask: np.ndarray) -> float:
    """Scaled noise std of the stacked residual, from the measurement's own high-frequency content."""
    sig = []
    for k in pb.meas:
        r = ((pb.meas[k] - ev.sim[k]) / pb.scale[k])[mask]
        sig.append(M.diff_noise(r))
    return max(float(np.sqrt(np.mean(np.square(sig)))), NOISE_FLOOR_SCALED)


NOISE_FLOOR_SCALED = 1e-3
"""Noise floor, as a fraction of each channel's std: a noiseless recording (a simulation's own
output) is compared at this resolution, not at the integrator's."""

