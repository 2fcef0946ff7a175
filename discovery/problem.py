"""A suspension-run recording as a problem to fit: the grid, the split, the simulation of a run.

`make_problem` puts the recording on a uniform grid of its own rate and splits it into
fitted and held-out samples. A drum run starts from rest at drum arc 0; measured time t_m
maps to simulated time T0 + offset + t_m, with T0 a lead-in and the offset in [0, P) (the
drum phase at the recording's start) found by `align`; the first whole revolutions (about
40 %) are fitted, the rest is held out, so a fit must carry forward in time. A base-excited
run (the run file's `base`) needs no alignment: its inputs are measured, and alternate
blocks of time are fitted and held out (white-noise excitation has no cycles).

Only the plant integrates (`drive_sim.plant.simulate`); `evaluate` samples its simulation
at the measured times.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.signal import fftconvolve

from .effects import Observed
from .io import DataError, Recording

BASE_BLOCKS = 10
"""A base-excited run is cut into this many blocks of time, alternately fitted and held out."""
BURN_IN_S = 0.5
"""A base-excited run's first samples (at most this long, 10 % of it) are neither fitted nor scored:
the rig's state at the first sample is unknown, the simulation starts at rest."""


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
        """The measured columns as the simulation's inputs, sample 0 at simulated time lead + offset.

        Given whenever the recording has columns, not only when the run file names some: a
        candidate may drive the run by a column the run file does not use (`channel:<column>`).
        """
        from drive_sim.plant.simulate import MeasuredInputs
        if not self.columns:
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


def speed_factor(pb: Problem) -> float:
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
    n = math.floor(t[-1] * rate) + 1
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


def sim_channels(res) -> dict[str, np.ndarray]:
    return {"travel": np.asarray(res.travel), "sprung": np.asarray(res.sprung), "unsprung": np.asarray(res.unsprung)}


def evaluate(pb: Problem, run, offset_s: float, sim=None, upto_s: float | None = None,
             offset_hi_s: float | None = None) -> Evaluation:
    """Simulated channels at the measured times; only up to recording time `upto_s` if given."""
    hi = offset_s if offset_hi_s is None else offset_hi_s
    res = sim if sim is not None else simulate_run(run, pb.sim_duration(hi, upto_s), pb.sim_dt_s,
                                                   pb.inputs(offset_s) if needs_inputs(run) else None)
    ts = pb.lead_s + offset_s + pb.t
    st = np.asarray(res.t)
    chans = sim_channels(res)
    out = {k: np.interp(ts, st, chans[k]) for k in pb.meas}
    if pb.is_base and "travel" in out:
        # the recorded travel is zeroed at its first sample, when the rig was not at rest: its level is a nuisance
        out["travel"] = out["travel"] + float(np.mean((pb.meas["travel"] - out["travel"])[pb.train]))
    aux = {"contact": np.interp(ts, st, np.asarray(res.contact, float)),
           "tire_force": np.interp(ts, st, np.asarray(res.tire_force)),
           "travel": np.interp(ts, st, chans["travel"])}
    return Evaluation(out, aux, offset_s)


def needs_inputs(run) -> bool:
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
    chans = sim_channels(res)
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



def drum_arc_m(pb: Problem, offset_s: float) -> np.ndarray:
    """Drum arc [m] under the wheel at each sample (a drum run)."""
    return (pb.lead_s + offset_s + pb.t) * pb.run.drum.speed_kmh / 3.6


def drum_angle_deg(pb: Problem, offset_s: float) -> np.ndarray | None:
    if pb.period_s is None:
        return None
    return np.degrees(drum_arc_m(pb, offset_s) / pb.run.drum.radius_m) % 360.0

