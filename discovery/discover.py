"""Suspension-run discovery: align, fit the baseline, fit every candidate effect, extend, decide.

The steps, in order (each is one function below):

1. `Problem`: the recording on a uniform grid of its own rate, the run file and the
   split into fitted and held-out samples. A drum run starts from rest at drum arc 0;
   measured time t_m maps to simulated time T0 + offset + t_m, with T0 a lead-in and
   the offset in [0, P) (the drum phase at the recording's start) found by the tool;
   the first whole revolutions (about 40 %) are fitted, the rest is held out, so a fit
   must carry forward in time. A base-excited run (the run file's `base`) needs no
   alignment: its inputs are measured, and alternate blocks of time are fitted and
   held out (white-noise excitation has no cycles).
2. `align`: coarse drum offset by FFT cross-correlation, refined later by least squares.
3. `fit`: scipy least_squares over the run's `free` parameters, the candidate's and the
   offset, on the fitted samples only; then the RMSE on the held-out samples and an
   information criterion n·ln(MSE) + k·ln(n).
4. `discover`: every candidate of the library is fitted, in each of its forms (nothing is
   screened out); then the best with every other as a pair, pairs of the strongest, and a
   third effect on top of a best pair, each counted only on a significant held-out gain
   (`heldout_z`); then data-driven terms (`extend`) on the baseline and on top of the best,
   and the check of unused channels. The verdict is `none`, `explained` or `unexplained`,
   with every model that cuts the held-out error significantly as a finding.

Only the plant integrates (`drive_sim.plant.simulate`); a candidate is the run with its
effect switched on in the run's own `effects` block (or a force input added).
"""
from __future__ import annotations

import itertools
import math
import time as _time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import fftconvolve

from .blas import one_blas_thread
from .effects import LIBRARY, Observed, Param
from .io import DataError, Recording, read_recording
from . import metrics as M
from .signals import filtered_derivative, rmse

NOISE_STRUCTURE_RATIO = 0.5
"""A residual whose non-noise part is below this fraction of the noise std fits to noise level."""
EXPLAINED_LEFT = 0.7
"""An effect explains the discrepancy when the held-out structure it leaves is at most this
fraction of the noise std (true hidden effects leave 0–0.5 by the estimator's scatter; a
drum runout half-fitted by a wrong pair left 1.0)."""
MIN_GAIN = 0.10
"""A candidate must cut the held-out RMSE by at least this much to count at all."""
PAIR_POOL = 3
"""Besides the best single with every other, pairs are formed among this many best singles."""
BASE_BLOCKS = 10
"""A base-excited run is cut into this many blocks of time, alternately fitted and held out."""
BURN_IN_S = 0.5
"""A base-excited run's first samples (at most this long, 10 % of it) are neither fitted nor scored:
the rig's state at the first sample is unknown, the simulation starts at rest."""
DRUM_ONLY = ("speed_error", "tire_enveloping", "frame_coupling")
"""Effects of the drum and its cams: not candidates on a base-excited rig."""


SIM_DT_S = 5e-4
"""Integrator step for fitting [s] when the contact is linear (point tire, no lift): RK4 at 0.5 ms is
within 1e-5 m of a 25 µs reference for these rigs (the tire mode is ~40 Hz, the fastest damper
lag allowed 1 ms), well inside any recording's noise, at a fifth of the plant's default cost."""
SIM_OUTPUT_HZ = 2500.0


CONTACT_DT_S = 2.5e-4
"""Step when the tire contact is nonlinear (area/volume tire, wheel lift): within 2e-5 m of a 25 µs
reference on the suite's lifting cases, where 0.5 ms was up to 10 times further off."""


def simulate_run(run, duration_s: float, dt_s: float | None = None, inputs=None):
    """The plant's one simulation path, imported late (numba compile on first use)."""
    from drive_sim.plant.simulate import simulate

    if dt_s is None:
        eff = run.effects
        nonlinear = (run.rig.tire.model != "point" or run.rig.tire.lift or eff.wheel_lift is not None
                     or (eff.tire_enveloping is not None and eff.tire_enveloping.model != "ring"))
        dt_s = CONTACT_DT_S if nonlinear else SIM_DT_S
    return simulate(run, duration_s, dt_s=dt_s, output_rate_hz=SIM_OUTPUT_HZ, inputs=inputs)


@dataclass
class Problem:
    run: object
    """drive_sim.plant.config.RunConfig"""
    t: np.ndarray
    """measured time [s] from the first sample, uniform"""
    meas: dict[str, np.ndarray]
    rate_hz: float
    period_s: float | None
    """drum period [s]; None for a base-excited run"""
    lead_s: float
    train: np.ndarray
    """samples the fit sees"""
    test: np.ndarray
    """held-out samples (scored only)"""
    split_s: float | None = None
    """drum runs: recording time [s] where the held-out part begins (a whole number of revolutions)"""
    path: str = ""
    sim_dt_s: float | None = None
    scale: dict[str, float] = field(default_factory=dict)
    columns: dict[str, np.ndarray] = field(default_factory=dict)
    """the recording's other numeric columns on the same grid: inputs the run names, channels to check"""
    block_s: float | None = None
    """base runs: length of the alternating fitted / held-out blocks [s]"""

    @property
    def is_base(self) -> bool:
        return getattr(self.run, "base", None) is not None

    @property
    def fit_upto_s(self) -> float:
        """Recording time the fit must simulate to (the last fitted sample)."""
        return float(self.t[self.train][-1])

    @property
    def unused(self) -> list[str]:
        """Columns the run file does not use: the channels checked against the residual."""
        used = {f.column for f in getattr(self.run, "forces", [])}
        if self.is_base:
            used.add(self.run.base.column)
        return [c for c in self.columns if c not in used]

    def inputs(self, offset_s: float):
        """The measured columns as the simulation's inputs, sample 0 at simulated time lead + offset."""
        from drive_sim.plant.simulate import MeasuredInputs
        if not self.is_base and not getattr(self.run, "forces", None):
            return None
        return MeasuredInputs(self.lead_s + offset_s, 1.0 / self.rate_hz, self.columns)

    def sim_duration(self, offset_hi_s: float, upto_s: float | None = None) -> float:
        """Simulated time needed to cover recording time `upto_s` at offsets up to `offset_hi_s`."""
        return self.lead_s + offset_hi_s + float(self.t[-1] if upto_s is None else upto_s) + 0.02

    def observed(self) -> Observed:
        rig = self.run.rig
        travel = self.meas.get("travel")
        tmax = float(np.max(travel)) if travel is not None else 0.05
        sk = getattr(rig.spring, "k_N_per_m", None)
        if sk is None:
            sk = float(np.max(np.abs(rig.spring.compression_force_N)) / max(np.max(np.abs(rig.spring.compression_travel_m)), 1e-3))
        dc = getattr(rig.damper, "c_compression_Ns_per_m", None)
        if dc is None:
            dc = float(np.max(np.abs(rig.damper.force_N)) / max(np.max(np.abs(rig.damper.velocity_m_per_s)), 1e-3))
        return Observed(tmax, rig.tire.c_Ns_per_m, sk, max(dc, 1.0),
                        rig.static_tire_load_N(), speed_factor(self) if self.period_s else 1.0, rig.tire.radius_m)


def speed_factor(pb: "Problem") -> float:
    """Drum speed over nominal from the recording's own periodicity.

    The autocorrelation's peak near one period (±10 %) gives a first estimate; the
    peak near k periods (k about half the revolutions recorded), searched within the
    first estimate's resolution, refines it k-fold without aliasing to another multiple.
    """
    key = "travel" if "travel" in pb.meas else next(iter(pb.meas))
    x = pb.meas[key] - pb.meas[key].mean()

    def corr(lag: int) -> float:
        a, b = x[:-lag], x[lag:]
        return float(a @ b / (np.sqrt((a @ a) * (b @ b)) or 1.0))

    def peak(lo: int, hi: int) -> float:
        lags = np.arange(max(lo, 1), min(hi, x.size - 10) + 1)
        c = np.array([corr(int(g)) for g in lags])
        i = int(np.argmax(c))
        if 0 < i < c.size - 1:  # parabolic refinement between samples
            den = c[i - 1] - 2 * c[i] + c[i + 1]
            return float(lags[i] + (0.5 * (c[i - 1] - c[i + 1]) / den if den < 0 else 0.0))
        return float(lags[i])

    p0 = pb.period_s * pb.rate_hz
    p1 = peak(int(0.9 * p0), int(1.1 * p0 + 1))
    k = max(1, int(pb.t[-1] / pb.period_s) // 2)
    if k > 1:
        pk = peak(int(k * p1 - 2 * k), int(k * p1 + 2 * k + 1))
        p1 = pk / k
    return float(p0 / p1)


def make_problem(rec: Recording, run, sim_dt_s: float | None = None) -> Problem:
    """Resample the recording onto a uniform grid at its own median rate; check it against the run file."""
    t = rec.t
    rate = rec.rate_hz
    declared = getattr(getattr(run, "sensor", None), "rate_hz", None)
    if declared and abs(rate - declared) > 0.02 * declared and "sensor" in getattr(run, "model_fields_set", set()):
        raise DataError(rec.path, f"sample rate {rate:.1f} Hz contradicts the run file's sensor.rate_hz {declared:g}",
                        rec.first_line, "time_s")
    n = int(math.floor(t[-1] * rate)) + 1
    tu = np.arange(n) / rate
    meas = {k: np.interp(tu, t, v) for k, v in rec.channels.items()}
    columns = {k: np.interp(tu, t, v) for k, v in rec.extra.items()}
    if "travel" in meas and np.ptp(meas["travel"]) > 0.5:
        raise DataError(rec.path, f"travel spans {np.ptp(meas['travel']):.2f} m; expected metres of a suspension "
                                  "stroke (a column in mm labelled _m?)", rec.first_line, "travel_m")
    needed = ([run.base.column] if run.base is not None else []) + [f.column for f in run.forces]
    for c in needed:
        if c not in columns:
            raise DataError(rec.path, f"the run file names column {c!r} (base/forces), which this recording does "
                                      f"not have; it has {sorted(columns) or 'no other numeric column'}", 1, c)
    flat = [k for k, x in meas.items() if np.ptp(x) == 0.0]
    if flat:
        raise DataError(rec.path, f"channel {flat[0]!r} is constant: nothing to compare with", rec.first_line, flat[0])
    scale = {k: max(float(np.std(x)), 1e-6) for k, x in meas.items()}
    if run.base is not None:
        return _base_problem(rec, run, tu, meas, columns, scale, rate, sim_dt_s)
    v = run.drum.speed_kmh / 3.6
    if v <= 0:
        raise DataError(rec.path, "the run file's drum.speed_kmh is 0: nothing to align a recording with", None, "drum.speed_kmh")
    period = 2 * math.pi * run.drum.radius_m / v
    if tu[-1] < 2 * period:
        raise DataError(rec.path, f"recording is {tu[-1]:.2f} s long; at least two drum revolutions "
                                  f"({2 * period:.2f} s) are needed to hold one out", rec.first_line + n - 1, "time_s")
    n_rev = int(tu[-1] // period)
    split = min(max(1, round(0.4 * n_rev)), n_rev - 1) * period
    return Problem(run, tu, meas, rate, period, LEAD_S, tu < split, tu >= split, split, rec.path, sim_dt_s, scale,
                   columns)


MIN_BASE_SAMPLES = 200
"""A base-excited recording needs at least this many samples (ten blocks of twenty)."""


def _base_problem(rec, run, tu, meas, columns, scale, rate, sim_dt_s) -> Problem:
    """A base-excited run: alternate blocks of time fitted and held out, after a burn-in."""
    if tu.size < MIN_BASE_SAMPLES:
        raise DataError(rec.path, f"{tu.size} samples; a base-excited run needs at least {MIN_BASE_SAMPLES} "
                                  f"(fitted and held-out blocks of time)", rec.first_line + tu.size - 1, "time_s")
    burn = min(BURN_IN_S, 0.1 * float(tu[-1]))
    block = (float(tu[-1]) - burn) / BASE_BLOCKS
    k = np.floor((tu - burn) / block).astype(int)
    live = tu >= burn
    return Problem(run, tu, meas, rate, None, LEAD_S, live & (k % 2 == 0), live & (k % 2 == 1), None, rec.path,
                   sim_dt_s, scale, columns, block)


# --- evaluating a parameter set ---------------------------------------------------

@dataclass
class Evaluation:
    sim: dict[str, np.ndarray]
    """simulated channels at the measured sample times"""
    aux: dict[str, np.ndarray]
    offset_s: float


def _sim_channels(res) -> dict[str, np.ndarray]:
    return {"travel": np.asarray(res.travel), "sprung": np.asarray(res.sprung), "unsprung": np.asarray(res.unsprung)}


def evaluate(pb: Problem, run, offset_s: float, sim=None, upto_s: float | None = None,
             offset_hi_s: float | None = None) -> Evaluation:
    """Simulated channels at the measured times; only up to recording time `upto_s` if given."""
    hi = offset_s if offset_hi_s is None else offset_hi_s
    res = sim if sim is not None else simulate_run(run, pb.sim_duration(hi, upto_s), pb.sim_dt_s,
                                                   pb.inputs(offset_s) if _needs_inputs(run) else None)
    ts = pb.lead_s + offset_s + pb.t
    st = np.asarray(res.t)
    chans = _sim_channels(res)
    out = {k: np.interp(ts, st, chans[k]) for k in pb.meas}
    if pb.is_base and "travel" in out:
        # the recorded travel is zeroed at its first sample, when the rig was not at rest: its level is a nuisance
        out["travel"] = out["travel"] + float(np.mean((pb.meas["travel"] - out["travel"])[pb.train]))
    aux = {"contact": np.interp(ts, st, np.asarray(res.contact, float)),
           "tire_force": np.interp(ts, st, np.asarray(res.tire_force)),
           "travel": np.interp(ts, st, chans["travel"])}
    return Evaluation(out, aux, offset_s)


def _needs_inputs(run) -> bool:
    return run.base is not None or bool(run.forces)


def align(pb: Problem, run, upto_s: float | None = None) -> tuple[float, object]:
    """Coarse offset in [0, P) (best least-squares match, all offsets at once by FFT), and the simulation used.

    A run with measured force inputs is aligned without them (their timing is what is being found).
    """
    upto = float(pb.t[-1] if upto_s is None else upto_s)
    if run.forces:
        run = run.model_copy(update={"forces": []})
    res = simulate_run(run, pb.sim_duration(1.05 * pb.period_s, upto), pb.sim_dt_s)
    st = np.asarray(res.t)
    grid = pb.lead_s + np.arange(int((st[-1] - pb.lead_s) * pb.rate_hz)) / pb.rate_hz
    n_off = int(pb.period_s * pb.rate_hz)
    sse = np.zeros(n_off)
    chans = _sim_channels(res)
    for k, m_all in pb.meas.items():
        m = m_all[pb.t <= upto]
        s = np.interp(grid, st, chans[k])
        nm = m.size
        if s.size < nm + n_off:
            raise RuntimeError("simulation shorter than the recording plus one period")
        w = 1.0 / pb.scale[k] ** 2
        cross = fftconvolve(s[: nm + n_off], m[::-1], mode="valid")[:n_off]
        s2 = np.convolve(s[: nm + n_off] ** 2, np.ones(nm), mode="valid")[:n_off]
        sse += w * (s2 - 2 * cross + np.sum(m**2))
    k0 = int(np.argmin(sse))
    frac = 0.0
    if 0 < k0 < n_off - 1:
        a, b, c = sse[k0 - 1], sse[k0], sse[k0 + 1]
        den = a - 2 * b + c
        frac = 0.5 * (a - c) / den if den > 0 else 0.0
    return (k0 + frac) / pb.rate_hz, res


LEAD_S = 0.5
"""Simulated lead-in before the earliest recording start [s]: the start-from-rest transient dies in it
(the rigs' slowest mode, the sprung mass at ~7 Hz with a damping ratio of 0.5–0.7, decays e-fold in
35–50 ms; even at a ratio of 0.2 the lead leaves a hundredth of it)."""


def revolutions(pb: Problem, offset_s: float) -> np.ndarray:
    """Drum revolution of each sample (base runs: its block of time)."""
    if pb.period_s is None:
        return np.floor(pb.t / pb.block_s).astype(int)
    return np.floor((pb.lead_s + offset_s + pb.t) / pb.period_s).astype(int)


# --- fitting ----------------------------------------------------------------------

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


def _space(pb: Problem, effects: tuple[str, ...], obs: Observed, hints: dict[str, Param] | None = None,
           held: dict[str, float] | None = None, forms: dict[str, str] | None = None):
    """Free + effect parameters of a candidate, its fixed values, and the run for a set of values.

    Entries of `effects` are library ids (in the form `forms` names, else their default), or
    data-driven terms (`data:<term>`, `data:drum_order:k`, `channel:<column>`) whose parameters
    come in `hints` (their search ranges, from the linear estimate). `held` values are kept as
    they are (an earlier fit's), not searched.
    """
    from drive_sim.plant.config import ForceInput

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
        hints: dict[str, Param] | None = None, held: "Fit | None" = None,
        start: dict[str, float] | None = None, forms: dict[str, str] | None = None) -> Fit:
    """Fit a candidate (its parameters, the run's free ones, the drum offset) on the fitted samples.

    With `held`, that fit's values and offset stay as they were and only the new entries'
    parameters are searched (the data-driven step on top of the best model). `start` gives
    starting values (a pair starts where its members' single fits ended); `forms` picks
    effects' other forms (`Effect.forms`).

    Each simulation serves every drum offset: the offset only moves the sample times, so its
    Jacobian column is the simulated signal's own rate, not one more simulation; the other
    columns are forward differences, one simulation each, from the simulation already made at
    the current point.
    """
    t0 = _time.perf_counter()
    held_vals = dict(held.values) if held is not None else None
    all_effects = tuple(held.effects) + tuple(effects) if held is not None else tuple(effects)
    forms = {**(held.forms if held is not None else {}), **(forms or {})}
    params, fixed, run_with = _space(pb, all_effects, obs, hints, held_vals, forms)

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
    offset_moves_inputs = use_offset and _needs_inputs(run0)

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
                                     pb.inputs(offset) if _needs_inputs(run) else None)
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
                chans = _sim_channels(res)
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
               _time.perf_counter() - t0, pinned, forms)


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


# --- the whole analysis -----------------------------------------------------------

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


def drum_arc_m(pb: Problem, offset_s: float) -> np.ndarray:
    """Drum arc [m] under the wheel at each sample (a drum run)."""
    return (pb.lead_s + offset_s + pb.t) * pb.run.drum.speed_kmh / 3.6


def drum_angle_deg(pb: Problem, offset_s: float) -> np.ndarray | None:
    if pb.period_s is None:
        return None
    return np.degrees(drum_arc_m(pb, offset_s) / pb.run.drum.radius_m) % 360.0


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


SECOND_Z = 4.0
"""A second (third) effect counts when its held-out change is this many noise standard errors
(`heldout_z`): about one chance in 30,000 that noise alone did it."""
SECOND_MSE = 0.02
"""... and it removes at least this much mean-square residual, as a fraction of the noise variance
(a component of 0.14 σ RMS): smaller gains are real but not worth a parameter."""


@one_blas_thread
def discover(pb: Problem, progress: Callable[[str], None] | None = None, candidates=None,
             max_nfev: int = 30, extend_model: bool = True) -> dict:
    """The whole analysis of one recording (see the module docstring); `result['ranked']` are the findings."""
    from . import extend

    say = progress or (lambda m: None)
    t_start = _time.perf_counter()
    obs = pb.observed()
    held_desc = (f"fitted on the first {pb.split_s / pb.period_s:.0f} revolutions" if pb.period_s else
                 f"alternate {pb.block_s:.2f} s blocks fitted and held out")
    span = f"{pb.t[-1] / pb.period_s:.1f} revolutions" if pb.period_s else f"{pb.t[-1]:.1f} s, base-excited"
    say(f"{pb.path}: baseline ({span} at {pb.rate_hz:.0f} Hz, {held_desc})")
    base = fit(pb, (), obs, max_nfev)
    sigma = noise_level(pb, base.evaluation, pb.test)
    result = {"path": pb.path, "noise_scaled": sigma, "baseline_fit": base, "fits": [], "time_s": 0.0,
              "ranked": [], "channels": None, "extension": None}
    if M.structure(base.test_cost, sigma) <= NOISE_STRUCTURE_RATIO * sigma:
        result.update(verdict="none", best=None)
        result["time_s"] = _time.perf_counter() - t_start
        return result

    def counts(f: Fit) -> bool:
        """A single: cuts the baseline's held-out error by MIN_GAIN, lowers the IC, no parameter on a bound."""
        return f.test_cost < (1 - MIN_GAIN) * base.test_cost and f.ic < base.ic and not f.at_bound

    def adds(f: Fit, over: Fit) -> bool:
        """A pair (triple) over its best member (pair): a significant, worthwhile held-out gain."""
        if f.at_bound or f.ic >= over.ic:
            return False
        z, gain = heldout_z(pb, f, over, sigma)
        return z >= SECOND_Z and gain >= SECOND_MSE * sigma**2

    def done(f: Fit) -> bool:
        return M.structure(f.test_cost, sigma) <= EXPLAINED_LEFT * sigma

    fits: list[Fit] = []

    def trial(effects: tuple[str, ...], label: str, start=None, forms=None) -> Fit:
        say(f"{pb.path}: {label}")
        f = fit(pb, effects, obs, max_nfev, start=start, forms=forms)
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
            if adds(f, min(a, b, key=lambda m: m.ic)):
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
        #    it; such a term set counts only where it beats the best named model by MIN_GAIN), on top
        #    of the best single (what a second library effect would only approximate, a viscous part
        #    beside a friction, may be a plain term) and on top of the best named model
        result["extension"] = {}
        tops = [("on_baseline", base)]
        if counted and not done(counted[0]):
            tops.append(("on_best_single", counted[0]))
        if current is not None and current is not tops[-1][1] and not done(current):
            tops.append(("on_best", current))
        for where, top in tops:
            label = f"on top of {top.name}" if top is not base else "on the baseline"
            say(f"{pb.path}: data-driven terms and unused channels {label}")
            ext = extend.extend(pb, top, obs, max_nfev)
            result["extension"][where] = ext["report"]
            result["channels"] = ext["channels"]
            f = ext["fit"]
            if f is None:
                continue
            fits.append(f)
            if top is base:
                ref = current or base
                ok = counts(f) and f.test_cost < (1 - MIN_GAIN) * ref.test_cost and f.ic < ref.ic
            else:
                ok = adds(f, top) and f.test_cost < (1 - MIN_GAIN) * top.test_cost
            if ok:
                ranked = sorted(ranked + [f], key=lambda f: f.ic)
        if current is not None and len(tops) == 1:  # the channels against the best model's residual
            result["channels"] = extend.channel_report(pb, current, obs)
    result["fits"] = fits
    best = ranked[0] if ranked else None
    explained = best is not None and done(best)
    result["ranked"] = ranked
    result["verdict"] = "explained" if explained else "unexplained"
    result["best"] = best if explained else None
    result["best_partial"] = best
    result["time_s"] = _time.perf_counter() - t_start
    return result


def validate_files(paths: list[str], run_path: str, progress=None, sim_dt_s: float | None = None) -> dict:
    """Read the run and the recordings; discover on each; one report per file plus the overall verdict."""
    from drive_sim.plant.config import load_run

    from .report import assemble  # report builds on this module

    run = load_run(run_path)
    reports = []
    for p in paths:
        rec = read_recording(p, kind="run")
        pb = make_problem(rec, run, sim_dt_s)
        res = discover(pb, progress)
        reports.append((pb, res))
    return assemble(reports, run_path)
