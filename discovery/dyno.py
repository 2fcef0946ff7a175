"""Damper dyno recordings: the thesis's velocity-only damper table, what it misses, and the gain.

Baseline (the thesis's damper, SPEC §5): force as a function of damper velocity
alone, a 36-point table from -v_max to +v_max, linearly interpolated. Fitted by
linear least squares on hat functions (one unknown per table point).

Candidate extensions, each one named term on top of the table:

- `gas_spring`:        F += A_gas·p_gas + k_gas·(x − x_mid)   [A_gas m², p_gas Pa from the file name, k_gas N/m]
- `damper_compliance`: F  = LP_τ(v)[T(v)], a first-order lag of the table force whose time
                       constant grows toward reversal, τ(v) = τ + τ_rev·exp(−|v|/v_c): a series
                       compliance k_s gives τ = c/k_s with c the table's local slope, steepest
                       near zero velocity   [τ s, τ_rev s, v_c m/s]
- `temperature_fade`:  F  = T(v)·(1 − β·(θ − 25 °C))                            [β 1/K]
- `coulomb_friction`:  F += F_c·tanh(v / 2 mm/s)                                [F_c N]
- `sensor_lag`:        F  = T(v(t − d)) (a pure delay between the force and displacement channels) [d s]

Every model is linear in its table and linear parameters once its nonlinear
parameters (τ, τ_rev, v_c, β, d) are fixed, so a fit is a bounded scalar search over the
nonlinear ones around an exact linear solve (variable projection).

Scoring is on data not used for fitting: where several files share a valving
setting, leave one whole file out; a file alone in its setting is split into
blocks of whole cycles (blocks of time when the stroke is not periodic), alternately
fitted and scored; `held_out` says which, per file.

On top of the best of these, the data-driven step (STLSQ over stroke/velocity products),
every unused channel (`channels.check`) and every per-file test condition of the sidecar are
tried, and kept only on held-out gain (`verdict.MIN_GAIN`). The verdict is `verdict.decide`'s,
against the force channel's own noise level.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
from numba import njit
from scipy.optimize import least_squares, minimize_scalar

from . import channels
from .blas import one_blas_thread
from .channels import ChannelCheck
from .conditions import find_sidecar
from .effects import LIBRARY
from .io import (
    DataError,
    Recording,
    cycle_starts,
    read_recording,
    trim_steady,
    valving_of,
)
from .metrics import diff_noise, structure
from .results import OPTIONAL, PRIVATE
from .signals import filtered_derivative, rmse
from .sparse import select
from .terms import meaning as term_meaning
from .terms import signal_meaning
from .verdict import MIN_GAIN, Verdict, cuts, decide, gain

N_TABLE = 36
T_REF_C = 25.0
V_EPS = 0.002  # [m/s] smoothing of sign(v) for Coulomb friction
CANDIDATES = ("gas_spring", "damper_compliance", "temperature_fade", "coulomb_friction", "sensor_lag")
PARAMS = {
    "gas_spring": {"A_gas_m2": "m^2", "k_gas_N_per_m": "N/m"},
    "damper_compliance": {"tau_s": "s", "tau_rev_s": "s", "v_c_m_per_s": "m/s"},
    "temperature_fade": {"beta_per_K": "1/K"},
    "coulomb_friction": {"F_c_N": "N"},
    "sensor_lag": {"delay_s": "s"},
}
BOUNDS = {"tau_s": (0.0, 0.08), "tau_rev_s": (0.0, 0.1), "v_c_m_per_s": (0.002, 0.1),
          "beta_per_K": (-0.01, 0.03), "delay_s": (0.0, 0.08)}
START = {"tau_s": 0.04, "tau_rev_s": 0.0, "v_c_m_per_s": 0.02, "delay_s": 0.04, "beta_per_K": 0.0}


@njit(cache=True)
def varying_lag(H, a):
    """Column-wise first-order lag y[i] = a[i]·y[i−1] + (1 − a[i])·H[i], settled on the first sample."""
    out = np.empty_like(H)
    out[0] = H[0]
    for i in range(1, H.shape[0]):
        for j in range(H.shape[1]):  # element by element: a row expression would allocate per sample
            out[i, j] = a[i] * out[i - 1, j] + (1.0 - a[i]) * H[i, j]
    return out


@dataclass
class DynoData:
    """One trimmed dyno file, ready to fit: SI units, force oriented to dissipate (F·v > 0 on average)."""

    name: str
    valving: str
    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    force: np.ndarray
    temp: np.ndarray
    p_gas: float
    cycle: np.ndarray
    """Whole-cycle index of each sample (counted from the first upward velocity crossing); for a
    non-periodic stroke (white noise) the index of its block of time."""
    flipped: bool = False
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    """The file's unused numeric columns (a coil voltage, a second sensor): checked against the residual."""
    periodic: bool = True
    conditions: dict = field(default_factory=dict)

    @cached_property
    def dt_s(self) -> float:
        """The sample step [s]."""
        return float(np.median(np.diff(self.t)))


MIN_SAMPLES = 100
"""A dyno file needs at least this many samples after trimming (two held-out blocks of fifty)."""
TIME_BLOCKS = 10
"""A non-periodic stroke is cut into this many blocks of time for held-out scoring."""
PERIODIC_CV = 0.25
"""A stroke is periodic when its cycle lengths vary by less than this (coefficient of variation)."""


def is_periodic(v: np.ndarray) -> bool:
    """At least four whole cycles of nearly equal length (a crank or sine stroke, not white noise)."""
    up = cycle_starts(v)
    if up.size < 5:
        return False
    lengths = np.diff(up)
    return float(np.std(lengths) / np.mean(lengths)) < PERIODIC_CV


def prepare(rec: Recording) -> DynoData:
    """Trim, differentiate and orient one dyno file; DataError naming the file when it cannot be used."""
    if rec.t.size < MIN_SAMPLES:
        raise DataError(rec.path, f"{rec.t.size} samples; a dyno recording needs at least {MIN_SAMPLES}",
                        rec.first_line + rec.t.size - 1)
    x0 = rec.channels["displacement"]
    if np.ptp(x0) == 0.0:
        raise DataError(rec.path, "the displacement is constant: the damper never moved", rec.first_line, "displacement")
    cutoff = min(20.0, 0.2 * rec.rate_hz)
    v0 = filtered_derivative(rec.t, x0, cutoff_hz=cutoff)
    periodic = is_periodic(v0)
    if periodic:
        rec = trim_steady(rec)
    t, x = rec.t, rec.channels["displacement"]
    if t.size < MIN_SAMPLES:
        raise DataError(rec.path, f"{t.size} samples left after trimming the run-up and stop; at least "
                                  f"{MIN_SAMPLES} are needed")
    v = filtered_derivative(t, x, cutoff_hz=cutoff) if periodic else _broadband_velocity(t, x)
    f = rec.channels["force"]
    # The load-cell polarity differs between sessions; a damper only dissipates.
    flipped = float(np.mean(f * v)) < 0
    f = -f if flipped else f
    temp = rec.channels.get("temperature", np.full_like(t, T_REF_C))
    if periodic:
        up = cycle_starts(v)
        cycle = np.searchsorted(up, np.arange(t.size), side="right")
    else:
        cycle = np.minimum((np.arange(t.size) * TIME_BLOCKS) // t.size, TIME_BLOCKS - 1)
    setting = str(rec.conditions.get("setting") or valving_of(rec.path) or Path(rec.path).name)
    gas = rec.conditions.get("gas_pressure_Pa", 0.0)
    return DynoData(Path(rec.path).name, setting, t, x, v, f, temp, float(gas), cycle, flipped,
                    dict(rec.extra), periodic, dict(rec.conditions))


def _broadband_velocity(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Velocity of a broadband (white-noise) stroke: filtered at 40 % of Nyquist, not at a stroke's 20 Hz."""
    fs = 1.0 / float(np.median(np.diff(t)))
    return filtered_derivative(t, x, cutoff_hz=0.2 * fs)


def hat_basis(v: np.ndarray, knots: np.ndarray) -> np.ndarray:
    """Hat functions of a piecewise-linear table, linear extrapolation beyond the ends (SPEC §5)."""
    n = knots.size
    k = np.clip(np.searchsorted(knots, v) - 1, 0, n - 2)
    w = (v - knots[k]) / (knots[k + 1] - knots[k])  # may leave [0, 1]: linear extrapolation
    out = np.zeros((v.size, n))
    rows = np.arange(v.size)
    out[rows, k] = 1.0 - w
    out[rows, k + 1] = w
    return out


def n_params(effects: tuple[str, ...], terms: tuple[str, ...]) -> int:
    """Unknowns of a model: the table, the effects' parameters, one coefficient per additive term."""
    return N_TABLE + sum(len(PARAMS[e]) for e in effects) + sum(not scales_table(t) for t in terms)


@dataclass
class DamperModel:
    """The table plus a set of effects; `theta` holds the nonlinear parameters (lags, delay, fade)."""

    effects: tuple[str, ...]
    knots: np.ndarray
    theta: dict[str, float] = field(default_factory=dict)
    theta_std: dict[str, float] = field(default_factory=dict)
    coef: np.ndarray | None = None
    cov: np.ndarray | None = None
    terms: tuple[str, ...] = ()
    """Data-driven linear terms on top (`term_column`): the extension beyond the library."""
    _hats: dict = field(default_factory=dict, repr=False)
    """hat_basis(v) per file: it depends on the knots only, not on the nonlinear parameters"""

    def design(self, d: DynoData) -> np.ndarray:
        if "sensor_lag" in self.effects:
            H = hat_basis(np.interp(d.t - self.theta["delay_s"], d.t, d.v), self.knots)
        else:
            if id(d) not in self._hats:
                self._hats[id(d)] = (d, hat_basis(d.v, self.knots))  # d kept: its id stays its own
            H = self._hats[id(d)][1]
        if "temperature_fade" in self.effects:
            H = H * (1.0 - self.theta["beta_per_K"] * (d.temp - T_REF_C))[:, None]
        for t in self.terms:
            if scales_table(t):
                H = H * _signal(d, parts(t)[0])[:, None]
        if "damper_compliance" in self.effects:
            # exact discretisation of dF/dt = (T(v) − F)/τ(v) at the sample step
            th = self.theta
            tau = th["tau_s"] + th["tau_rev_s"] * np.exp(-np.abs(d.v) / th["v_c_m_per_s"])
            a = np.exp(-d.dt_s / np.maximum(tau, 1e-6))
            H = varying_lag(np.ascontiguousarray(H), a)
        cols = [H]
        if "gas_spring" in self.effects:
            cols += [np.full((d.t.size, 1), d.p_gas), (d.x - 0.5 * (d.x.min() + d.x.max()))[:, None]]
        if "coulomb_friction" in self.effects:
            cols.append(np.tanh(d.v / V_EPS)[:, None])
        cols += [term_column(d, name)[:, None] for name in self.terms if not scales_table(name)]
        return np.hstack(cols)

    def n_params(self) -> int:
        return n_params(self.effects, self.terms)

    def fit_linear(self, data: list[DynoData], with_cov: bool = False, residual: bool = False):
        """Exact linear solve for the table and linear parameters; returns the SSE (or the residual).

        By the normal equations, accumulated file by file: 38 unknowns against thousands of
        samples, well conditioned by a light second-difference penalty that keeps table
        points without data defined. Columns are scaled to unit RMS first (a gas pressure
        column is ~1e6 Pa, a hat ~1). Callers hold BLAS to one thread (`one_blas_thread`):
        a multi-threaded BLAS on a busy 2-core machine is tens of times slower here.
        """
        X = [self.design(d) for d in data]
        n = sum(x.shape[0] for x in X)
        G = sum(x.T @ x for x in X)
        b = sum(x.T @ d.force for x, d in zip(X, data))
        yy = sum(float(d.force @ d.force) for d in data)
        y_mean = sum(float(d.force.sum()) for d in data) / n
        std_y = np.sqrt(max(yy / n - y_mean**2, 0.0))
        D = np.diff(np.eye(N_TABLE), 2, axis=0)
        D = np.hstack([D, np.zeros((D.shape[0], G.shape[0] - N_TABLE))]) * (1e-3 * np.sqrt(n) * std_y / 100)
        col = np.sqrt(np.diag(G) / n)
        col[col == 0] = 1.0
        Ds = D / col
        N = G / np.outer(col, col) + Ds.T @ Ds
        N[np.diag_indices_from(N)] += 1e-9 * np.trace(N) / N.shape[0]
        self.coef = np.linalg.solve(N, b / col) / col
        if residual:
            return np.concatenate([d.force - x @ self.coef for x, d in zip(X, data)])
        sse = max(yy - 2.0 * float(self.coef @ b) + float(self.coef @ G @ self.coef), 0.0)
        if with_cov:
            # Jacobian uncertainty, inflated for the residual's autocorrelation (samples are not independent)
            r = np.concatenate([d.force - x @ self.coef for x, d in zip(X, data)])
            sse = float(r @ r)
            rho = float(np.corrcoef(r[:-1], r[1:])[0, 1]) if r.size > 3 else 0.0
            inflate = (1 + rho) / max(1 - rho, 1e-3)
            s2 = sse / max(n - G.shape[0], 1) * inflate
            self.cov = s2 * np.linalg.inv(N) / np.outer(col, col)
        return sse

    def fit(self, data: list[DynoData], start: dict[str, float] | None = None) -> DamperModel:
        """Fit on `data`: the table exactly, the nonlinear parameters by search around it.

        One nonlinear parameter: a bounded scalar search. Several: without `start`, one round of
        scalar searches, one parameter at a time over its whole range (a coarse global look),
        then Gauss–Newton on all of them together (least_squares on the residual, the table
        solved exactly at every step: variable projection); with `start` (a neighbouring fold's
        values) the Gauss–Newton step alone.
        """
        nonlin = [p for e in self.effects for p in PARAMS[e] if p in BOUNDS]
        if not nonlin:
            self.fit_linear(data, with_cov=True)
            return self
        for p in nonlin:
            self.theta[p] = float(np.clip((start or {}).get(p, START[p]), *BOUNDS[p]))
        if len(nonlin) == 1 or start is None:
            for p in nonlin:
                def sse(val: float, p: str = p) -> float:
                    self.theta[p] = val
                    return self.fit_linear(data)
                res = minimize_scalar(sse, bounds=BOUNDS[p], method="bounded",
                                      options={"xatol": 1e-5 if p == "beta_per_K" else 1e-4})
                self.theta[p] = float(res.x)
        if len(nonlin) > 1:
            lo = np.array([BOUNDS[p][0] for p in nonlin])
            span = np.array([BOUNDS[p][1] - BOUNDS[p][0] for p in nonlin])

            def resid(u: np.ndarray) -> np.ndarray:
                self.theta.update(zip(nonlin, (lo + u * span).tolist()))
                return self.fit_linear(data, residual=True)

            u0 = np.clip((np.array([self.theta[p] for p in nonlin]) - lo) / span, 0.0, 1.0)
            sol = least_squares(resid, u0, bounds=(0.0, 1.0), diff_step=1e-4, xtol=1e-4, ftol=1e-7, max_nfev=60)
            self.theta.update(zip(nonlin, (lo + sol.x * span).tolist()))
        self.theta_std = self._theta_std(data, nonlin)
        return self

    def _theta_std(self, data: list[DynoData], nonlin: list[str]) -> dict[str, float]:
        """Std of the nonlinear parameters from the curvature of the profiled SSE."""
        out = {}
        n = sum(d.t.size for d in data)
        f0 = self.fit_linear(data)  # at the fitted point, which each step below restores
        s2 = f0 / max(n - self.n_params(), 1)
        for p in nonlin:
            p0 = self.theta[p]
            h = 1e-3 * (BOUNDS[p][1] - BOUNDS[p][0])
            self.theta[p] = p0 + h
            fp = self.fit_linear(data)
            self.theta[p] = p0 - h
            fm = self.fit_linear(data)
            self.theta[p] = p0
            curv = (fp - 2 * f0 + fm) / h**2
            out[p] = float(np.sqrt(2 * s2 / curv)) if curv > 0 else float("inf")
        self.fit_linear(data, with_cov=True)
        return out

    def predict(self, d: DynoData) -> np.ndarray:
        return self.design(d) @ self.coef

    def parameters(self) -> dict[str, tuple[float, float]]:
        """Effect parameters and data-driven terms' coefficients (name -> (value, std)), SI units.

        A term's coefficient is in N per unit of the term (`data:x*sign(v)` in N/m, a channel in
        N per unit of its column).
        """
        out: dict[str, tuple[float, float]] = {}
        i = N_TABLE
        for e in self.effects:
            for p in PARAMS[e]:
                if p in BOUNDS:
                    out[p] = (self.theta[p], self.theta_std.get(p, float("nan")))
                else:
                    out[p] = (float(self.coef[i]), float(np.sqrt(max(self.cov[i, i], 0.0))))
                    i += 1
        for t in self.terms:
            if not scales_table(t):
                out[_entry(t)] = (float(self.coef[i]), float(np.sqrt(max(self.cov[i, i], 0.0))))
                i += 1
        return out


BLOCK_CYCLES = 2
"""A lone periodic file is held out in alternate blocks of this many whole cycles ..."""
SHORT_CYCLES = 8
"""... or, with fewer cycles than this (a 7-cycle file whose run-up and stop were cut), alternate
single cycles: the file is still held out, on every other cycle."""


def block_cycles_of(d: DynoData, block_cycles: int = BLOCK_CYCLES) -> int:
    """Cycles per held-out block of a lone periodic file."""
    return block_cycles if np.unique(d.cycle).size >= SHORT_CYCLES else 1


def groups_of(data: list[DynoData]) -> dict[str, list[DynoData]]:
    """The files of each setting (one table each), in the order given."""
    groups: dict[str, list[DynoData]] = {}
    for d in data:
        groups.setdefault(d.valving, []).append(d)
    return groups


def held_out(data: list[DynoData]) -> dict[str, str]:
    """How each file is held out, in words: the split `folds` actually makes."""
    out = {}
    for g, members in groups_of(data).items():
        for d in members:
            if len(members) > 1:
                others = len(members) - 1
                out[d.name] = (f"file by file: left out whole, predicted from the other {others} "
                               f"file{'s' if others > 1 else ''} of setting {g}")
            elif d.periodic:
                k = block_cycles_of(d)
                out[d.name] = ("whole cycles: alternate " + (f"blocks of {k} cycles" if k > 1 else "cycles")
                               + " fitted and scored")
            else:
                out[d.name] = f"blocks of time: {TIME_BLOCKS} blocks, alternate ones fitted and scored (not periodic)"
    return out


def folds(data: list[DynoData], block_cycles: int = BLOCK_CYCLES) -> list[tuple[list[DynoData], list[DynoData]]]:
    """(train, test) splits: leave one whole file out within a valving group; whole-cycle blocks for a lone file."""
    out = []
    for members in groups_of(data).values():
        if len(members) > 1:
            for i, d in enumerate(members):
                out.append(([m for j, m in enumerate(members) if j != i], [d]))
        else:
            d = members[0]
            block = (d.cycle // (block_cycles_of(d, block_cycles) if d.periodic else 1)) % 2
            if np.unique(block).size < 2:
                raise DataError(d.name, "too short to hold anything out: fewer than two whole cycles "
                                        "(or blocks of time) after the run-up and stop were cut")
            a, b = _subset(d, block == 0), _subset(d, block == 1)
            out += [([a], [b]), ([b], [a])]
    return out


def _subset(d: DynoData, mask: np.ndarray) -> DynoData:
    return DynoData(d.name, d.valving, d.t[mask], d.x[mask], d.v[mask], d.force[mask], d.temp[mask], d.p_gas,
                    d.cycle[mask], d.flipped, {k: c[mask] for k, c in d.extra.items()}, d.periodic, d.conditions)


def knots_for(data: list[DynoData]) -> np.ndarray:
    vmax = max(float(np.abs(d.v).max()) for d in data)
    return np.linspace(-vmax, vmax, N_TABLE)


@dataclass
class CandidateScore:
    effects: tuple[str, ...]
    heldout_rmse: float
    per_file: dict[str, float]
    ic: float
    n_params: int
    theta: dict[str, dict[str, float]] = field(default_factory=dict)
    """the nonlinear parameters of the last fold fitted per setting: where the final fit starts"""


DATA_TERMS = ("x", "x*sign(v)", "x*v", "x^2", "x^3", "|v|*v")
"""The dyno's data-driven term library (x the stroke from its mid-point [m], v [m/s]); sign(v)
alone is `coulomb_friction`, a named candidate."""
MULTIPLIERS = ("sign(v)", "v", "table")
"""What a channel or condition term multiplies: `channel:C*sign(v)` is C·sign(v); `condition:C*table`
scales the table itself (force proportional to the condition, no coefficient of its own)."""


def parts(term: str) -> tuple[str, str]:
    """(`channel:C` or `condition:C`, multiplier) of a term; the multiplier is '1' for the signal alone."""
    for m in MULTIPLIERS:
        if term.endswith("*" + m):
            return term[: -len(m) - 1], m
    return term, "1"


def _signal(d: DynoData, source: str) -> np.ndarray:
    """A channel's samples, or a per-file condition as a constant column."""
    kind, _, name = source.partition(":")
    return d.extra[name] if kind == "channel" else np.full(d.t.size, float(d.conditions[name]))


def term_column(d: DynoData, name: str) -> np.ndarray:
    """One data-driven term on a file: products of stroke, velocity and sign(v), or a channel or a
    per-file condition alone, times sign(v) or times v."""
    x = d.x - 0.5 * (d.x.min() + d.x.max())
    sg = np.tanh(d.v / V_EPS)
    if name.startswith(("channel:", "condition:")):
        source, times = parts(name)
        return _signal(d, source) * {"1": 1.0, "sign(v)": sg, "v": d.v}[times]
    return {"x": x, "sign(v)": sg, "x*sign(v)": x * sg, "x*v": x * d.v, "x^2": x * x, "x^3": x ** 3,
            "|v|*v": np.abs(d.v) * d.v}[name]


def scales_table(term: str) -> bool:
    """A `*table` term multiplies the table's columns instead of adding one (no parameter)."""
    return term.endswith("*table")


def grouped(names) -> list[tuple[str, list[str] | None]]:
    """A model's parts in order: (effect or term, None), or (`channel:C`/`condition:C`, its multipliers)
    once per channel or condition."""
    out: list[tuple[str, list[str] | None]] = []
    uses: dict[str, list[str]] = {}
    for n in names:
        if not n.startswith(("channel:", "condition:")):
            out.append((n, None))
            continue
        source, times = parts(n)
        if source not in uses:
            uses[source] = []
            out.append((source, uses[source]))
        uses[source].append(times)
    return out


def label(names) -> str:
    """A model's short name: the terms of one channel or condition said once, `channel:C×(1, sign(v), v)`."""
    return "+".join(n if uses is None or uses == ["1"] else f"{n}×({', '.join(uses)})" for n, uses in grouped(names))


def score(effects: tuple[str, ...], splits, terms: tuple[str, ...] = ()) -> CandidateScore:
    """Held-out RMSE over all folds, and an information criterion on it.

    IC = n_eff·ln(MSE_heldout) + k·ln(n_eff): the held-out error, with a BIC-like
    penalty per parameter; n_eff counts whole cycles scored (samples within a
    cycle are strongly correlated, so counting samples would make the penalty vanish).
    """
    sq, n, per_file, n_cycles, theta = 0.0, 0, {}, 0, {}
    for train, test in splits:
        g = test[0].valving
        m = DamperModel(effects, knots_for(train), terms=terms).fit(train, start=theta.get(g) or None)
        theta[g] = dict(m.theta)
        for d in test:
            r = d.force - m.predict(d)
            sq += float(r @ r)
            n += r.size
            n_cycles += int(np.unique(d.cycle).size)
            per_file.setdefault(d.name, []).append(r)
    per_file = {k: rmse(np.concatenate(v)) for k, v in per_file.items()}
    mse = sq / n
    k = n_params(effects, terms)
    return CandidateScore(effects + terms, float(np.sqrt(mse)), per_file,
                          n_cycles * np.log(mse) + k * np.log(n_cycles), k, theta)


def near_reversal(d: DynoData) -> np.ndarray:
    """Samples near a velocity reversal: |v| below 20 % of the file's largest."""
    return np.abs(d.v) < 0.2 * np.abs(d.v).max()


def residual_evidence(d: DynoData, r: np.ndarray) -> dict[str, float]:
    """Correlations of a residual with the candidate signals."""
    def corr(a):
        a = np.asarray(a, float)
        return float(np.corrcoef(r, a)[0, 1]) if np.std(a) > 0 else 0.0
    acc = np.gradient(d.v, d.t)
    near_rev = near_reversal(d)
    return {
        "corr_velocity_sign": corr(np.sign(d.v)),
        "corr_position": corr(d.x),
        "corr_acceleration": corr(acc),
        "corr_temperature": corr(d.temp),
        "rmse_near_reversal_N": rmse(r[near_rev]),
        "rmse_elsewhere_N": rmse(r[~near_rev]),
    }


@dataclass
class DynoVerdict:
    """The verdict against the force channel's noise level, and where the remainder sits."""

    verdict: Verdict
    noise_N: float
    where: str | dict | None = None


def _verdict(data: list[DynoData], full: dict, findings: list[DynoFinding], base: CandidateScore) -> DynoVerdict:
    """Compare held-out errors with the force channel's own noise level (differences of the residual)."""
    noise = float(np.sqrt(np.mean([diff_noise(d.force - full[()][d.valving].predict(d)) ** 2 for d in data])))
    best = findings[0] if findings else None
    v = decide(base.heldout_rmse, best.evidence["heldout_rmse_N"] if best is not None else None, noise)
    if v is not Verdict.UNEXPLAINED:
        return DynoVerdict(v, noise)
    if best is None:
        return DynoVerdict(v, noise, "no candidate improves on held-out data")
    left = structure(best.evidence["heldout_rmse_N"], noise)
    near, far = [], []
    for d in data:
        r = d.force - full[best.key][d.valving].predict(d)
        rev = near_reversal(d)
        near.append(r[rev])
        far.append(r[~rev])
    return DynoVerdict(v, noise, {"structure_left_N": left, "structure_left_over_noise": left / noise,
                                  "rms_near_reversal_N": rmse(np.concatenate(near)),
                                  "rms_elsewhere_N": rmse(np.concatenate(far)),
                                  "note": "the findings are real held-out gains; what they leave is still above noise"})


def _entry(term: str) -> str:
    """A data-driven term as a finding names it: `data:<term>`; a channel or condition term as it is."""
    return term if term.startswith(("channel:", "condition:")) else f"data:{term}"


def _split(key: tuple[str, ...]) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(library effects, data terms) of a scored combination."""
    return tuple(k for k in key if k in PARAMS), tuple(k for k in key if k not in PARAMS)


def usable_channels(data: list[DynoData]) -> tuple[list[str], dict[str, str]]:
    """Columns every file has beside force and stroke (in name order: the order the terms are offered
    in), and those left out with the reason."""
    return channels.usable([{c: d.extra[c] for c in sorted(d.extra)} for d in data],
                           [{"force": d.force, "stroke": d.x, "velocity": d.v} for d in data])


NOT_CONDITIONS = ("setting", "gas_pressure_Pa", "speed_m_per_s", "cycles", "trial")
"""Conditions not offered to the residual check: the setting names the table, the gas pressure feeds
`gas_spring`, the stroke speed is the table's own argument, cycles and trial number are bookkeeping."""
CONSEQUENCE = "a reaction load cell, a pressure behind the piston"
"""Channels of a dyno that follow the force rather than set it."""


def usable_conditions(data: list[DynoData]) -> tuple[list[str], dict[str, str]]:
    """Numeric per-file conditions every file has that differ between files of one setting.

    A condition that is the same in every file of its setting is already in that setting's table.
    """
    common = set.intersection(*(set(d.conditions) for d in data)) if data else set()
    given = set().union(*(set(d.conditions) for d in data)) - set(NOT_CONDITIONS)
    keep, skipped = [], {c: "not given for every file" for c in sorted(given - common)}
    for c in sorted(common - set(NOT_CONDITIONS)):
        if any(len({d.conditions[c] for d in ms}) > 1 for ms in groups_of(data).values()):
            keep.append(c)
        else:
            skipped[c] = "the same in every file of its setting: that setting's table already carries it"
    return keep, skipped


def _varies_in_training(splits, c: str) -> bool:
    """An additive condition term needs two values among the files each fold is fitted on."""
    return all(len({d.conditions[c] for d in train}) > 1 for train, _ in splits)


def _extend(data, splits, best_score: CandidateScore, groups, say) -> tuple[dict, list, ChannelCheck, dict]:
    """The data-driven step: STLSQ over stroke/velocity products and the channels, kept on held-out gain;
    then every unused channel and every per-file condition on its own, on top of the best model.

    Terms are chosen on the best model's residual (fitted per setting on all files; alternate
    blocks of its cycles fitted and held out), then the kept set is scored exactly like a
    candidate, on the held-out folds, on top of the best model. A condition (a band tension, a
    coil current from the sidecar) is a constant per file: it is tried as the table scaled by it
    (force proportional to the condition, nothing more to fit) and, where every fold's fitted
    files hold two values of it, as c, c·sign(v), c·v terms.
    """
    best = best_score.effects
    keep, skipped = usable_channels(data)
    library = list(DATA_TERMS) + [f"channel:{c}{m}" for c in keep for m in ("", "*sign(v)", "*v")]
    models = {g: DamperModel(best, knots_for(ms)).fit(ms, start=best_score.theta.get(g) or None)
              for g, ms in groups.items()}
    y = np.concatenate([d.force - models[d.valving].predict(d) for d in data])
    X = np.column_stack([np.concatenate([term_column(d, t) for d in data]) for t in library])
    odd = np.concatenate([(d.cycle // (block_cycles_of(d) if d.periodic else 1)) % 2 == 1 for d in data])
    sp = select(X, y, ~odd, odd, min_gain=MIN_GAIN, max_terms=3)
    chosen = tuple(library[j] for j in sp.support)
    report = {"library": [_entry(t) for t in library], "linear_support": [_entry(t) for t in chosen],
              "linear_heldout_gain": sp.gain}
    scores = []
    if chosen:
        say(f"dyno: data-driven terms {', '.join(chosen)} on top of {'+'.join(best) or 'the table'}")
        sc = score(best, splits, chosen)
        report["heldout_gain_over_best"] = gain(sc.heldout_rmse, best_score.heldout_rmse)
        scores.append(sc)
    force = np.concatenate([d.force for d in data])

    def gain_of(c: str) -> tuple[float, list[str]]:
        terms = [f"channel:{c}", f"channel:{c}*sign(v)", f"channel:{c}*v"]
        say(f"dyno: channel {c}")
        sc = score(best, splits, tuple(terms))
        scores.append(sc)
        return gain(sc.heldout_rmse, best_score.heldout_rmse), terms

    checked = channels.check(keep, skipped, lambda c: np.concatenate([d.extra[c] for d in data]), y, "force", force,
                             gain_of, CONSEQUENCE)
    cond_keep, cond_skipped = usable_conditions(data)
    conditions = {"per_file": {d.name: {k: v for k, v in d.conditions.items() if k != "setting"} for d in data},
                  "checked": {}, "skipped": cond_skipped}
    for c in cond_keep:
        say(f"dyno: condition {c}")
        out = {}
        sc = score(best, splits, (f"condition:{c}*table",))
        out["proportional"] = {"terms": [f"condition:{c}*table"],
                               "heldout_gain": gain(sc.heldout_rmse, best_score.heldout_rmse)}
        scores.append(sc)
        if _varies_in_training(splits, c):
            terms = (f"condition:{c}", f"condition:{c}*sign(v)", f"condition:{c}*v")
            sc = score(best, splits, terms)
            out["additive"] = {"terms": list(terms), "heldout_gain": gain(sc.heldout_rmse, best_score.heldout_rmse)}
            scores.append(sc)
        else:
            out["additive"] = ("not tried: some fold is fitted on files with one value of it, so a term in it "
                               "cannot be told from the table")
        conditions["checked"][c] = out
    return report, scores, checked, conditions


FINDINGS_ORDER = ("by the information criterion, best first: the held-out error with a charge per parameter, so a "
                  "model with fewer parameters can come before one with a slightly larger gain")
PHYSICAL_SIGN = {"k_gas_N_per_m": "a gas spring stiffens as it is compressed (k_gas > 0)",
                 "F_c_N": "friction opposes the motion (F_c > 0)",
                 "beta_per_K": "oil thins as it warms, so the force falls (beta > 0)"}
"""Named parameters whose sign is the physics; with the force oriented to dissipate, each must be > 0."""


def stand_ins(params: dict[str, float], unc: dict[str, float]) -> dict[str, str]:
    """Parameters whose fitted sign no physical cause of that name can have (beyond 2σ): the term
    then stands in for something else, and its value is no physical one."""
    out = {}
    for key, v in params.items():
        why = PHYSICAL_SIGN.get(key.split("@")[0])
        u = unc.get(key, 0.0)
        if why and v < 0 and not (np.isfinite(u) and abs(v) <= 2 * u):
            out[key] = f"stands in for something else: {v:.3g} has the wrong sign, and {why}"
    return out


@dataclass
class DynoFinding:
    """A model that cut the baseline's held-out error and its information criterion."""

    effect: str
    """short label (`label`)"""
    effects: list[str]
    parameters: dict[str, float]
    """`<parameter>@<setting>`, SI"""
    uncertainty: dict[str, float]
    stands_in: dict[str, str]
    gain: float
    evidence: dict
    key: tuple[str, ...] = field(default=(), metadata=PRIVATE)
    """the scored combination: the key of its fitted models"""


@dataclass
class DynoReport:
    """`analyse`'s result: what `camdrum validate` writes for dyno files (`results.to_json`)."""

    kind: str = field(default="dyno", init=False)
    files: list[str] = field(default_factory=list)
    settings: dict[str, str] = field(default_factory=dict)
    held_out: dict[str, str] = field(default_factory=dict)
    flipped_polarity: list[str] = field(default_factory=list)
    baseline: dict = field(default_factory=dict)
    candidates: list[dict] = field(default_factory=list)
    findings: list[DynoFinding] = field(default_factory=list)
    findings_order: str = FINDINGS_ORDER
    channels: ChannelCheck | None = None
    conditions: dict = field(default_factory=dict)
    extension: dict = field(default_factory=dict)
    verdict: Verdict = Verdict.NONE
    noise_N: float = 0.0
    where: str | dict | None = field(default=None, metadata=OPTIONAL)
    models: dict = field(default_factory=dict, metadata=PRIVATE)
    """the final models per scored combination and setting (fitted on all its files)"""
    data: list[DynoData] = field(default_factory=list, metadata=PRIVATE)


@one_blas_thread
def analyse(paths: list[str | Path], progress=None, candidates: tuple[str, ...] = CANDIDATES,
            sidecar=None) -> DynoReport:
    """Baseline, every candidate and every pair, the data-driven step, the channels and the conditions.

    `sidecar` None: the `conditions.yaml` beside the files, if there is one.
    """
    if sidecar is None:
        sidecar = find_sidecar(paths)[0]
    data = []
    for p in paths:
        rec = read_recording(p, kind="dyno", sidecar=sidecar)
        try:
            data.append(prepare(rec))
        except DataError:
            raise
        except (ValueError, IndexError, FloatingPointError, np.linalg.LinAlgError) as exc:
            raise DataError(p, f"cannot be analysed as a dyno recording ({type(exc).__name__}); check that it "
                               "holds a moving stroke and a force") from None
    splits = folds(data)
    say = progress or (lambda msg: None)
    combos = [()] + [(e,) for e in candidates] + list(itertools.combinations(candidates, 2))
    scores = []
    for i, c in enumerate(combos):
        say(f"dyno: scoring {'+'.join(c) or 'baseline'} ({i + 1}/{len(combos)})")
        scores.append(score(c, splits))
    base = scores[0]
    groups = groups_of(data)
    ranked = sorted(scores[1:], key=lambda s: s.ic)
    best = ranked[0] if ranked and ranked[0].ic < base.ic else base
    extension, more, checked, conditions = _extend(data, splits, best, groups, say)
    scores += [sc for sc in more if cuts(sc.heldout_rmse, best.heldout_rmse)]
    ranked = sorted(scores[1:], key=lambda s: s.ic)
    # the table belongs to a valving setting: final models are fitted per group on all its files
    full = {}
    for s_ in [base] + ranked:
        fx, extra = _split(s_.effects)
        full[s_.effects] = {g: DamperModel(fx, knots_for(ms), terms=extra).fit(ms, start=s_.theta.get(g) or None)
                            for g, ms in groups.items()}
    findings = []
    for s_ in ranked:
        g_ = gain(s_.heldout_rmse, base.heldout_rmse)
        if s_.ic >= base.ic or g_ <= 0:  # ranked by the information criterion: any held-out gain is a finding
            continue
        params, unc = {}, {}
        for g, m in full[s_.effects].items():
            varied_p = len({d.p_gas for d in groups[g]}) > 1
            for k, (v, u) in m.parameters().items():
                if k == "A_gas_m2" and not varied_p:
                    continue  # one gas pressure only: the offset is the table's, not identifiable
                params[f"{k}@{g}"], unc[f"{k}@{g}"] = v, u
        names = [e if e in PARAMS else _entry(e) for e in s_.effects]
        findings.append(DynoFinding(
            label(names), names, params, unc, stand_ins(params, unc), g_,
            {"heldout_rmse_N": s_.heldout_rmse, "ic": s_.ic, "delta_ic": s_.ic - base.ic, "n_params": s_.n_params,
             "heldout_rmse_per_file_N": s_.per_file, "meaning": _meaning(s_.effects)},
            s_.effects))
    evidence = {d.name: residual_evidence(d, d.force - full[()][d.valving].predict(d)) for d in data}
    v = _verdict(data, full, findings, base)
    return DynoReport(
        files=[d.name for d in data],
        settings={d.name: d.valving for d in data},
        held_out=held_out(data),
        flipped_polarity=[d.name for d in data if d.flipped],
        baseline={"model": "force = table(velocity), 36 points", "rmse": base.heldout_rmse,
                  "rmse_per_file": base.per_file, "ic": base.ic, "residual": evidence},
        candidates=[{"effects": list(s_.effects), "heldout_rmse": s_.heldout_rmse, "ic": s_.ic} for s_ in scores],
        findings=findings, channels=checked, conditions=conditions, extension=extension,
        verdict=v.verdict, noise_N=v.noise_N, where=v.where, models=full, data=data)


def _meaning(key: tuple[str, ...]) -> str:
    """Words for a model: each effect's and term's meaning, a channel's or condition's terms said once."""
    return " / ".join(signal_meaning(e, ["" if u == "1" else u for u in uses]) if uses is not None
                      else LIBRARY[e].meaning if e in LIBRARY else term_meaning(e) for e, uses in grouped(key))
