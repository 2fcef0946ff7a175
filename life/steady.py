"""A whole test program on the suspension model, with the periodic-steady-state shortcut.

The program's steps run in order, as the PLC runs them (networks 16, 19, 21): each
step's rotations are counted from the moment its speed is written, the last step
of the last pass runs on to the count limit, and the limit cuts the program short.
Every speed change is simulated in full at the drive's ramp. At constant speed
the suspension is simulated revolution by revolution until its state at the same
drum angle repeats (`Convergence`, with period 1 up to `max_period` revolutions);
from there the last period stands for the remaining whole periods of the step,
added with their count to the tallies (histograms, rainflow, events, energy), and
only the leftover revolutions and the last fraction are simulated again.

The temperatures are a slow state: each simulated piece hands its mean heat to
the thermal model; the repeated part hands its mean heat once, for its whole
duration, and the thermal model advances exactly over it, switching the cooling
relays where their thresholds are crossed.

Every simulated piece hands its heat over in `thermal_step_s` slices of the actual
signal. `shortcut=False` simulates every revolution: the reference for the honesty check.
"""
from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from drive_sim.plant import quarter_car as qc
from drive_sim.plant.config import RunConfig
from life.mechanics import STATE, TWO_PI, LifeError, Mechanics, Segment
from life.settings import Convergence, LifeSettings
from life.tally import CHANNELS, Summary, Tally, join, summarize
from life.thermal import ThermalModel, ThermalRecord
from networks.program_file import TestProgram

ANGLE_EPS = 1e-9
BLOCK_TRACE_POINTS = 720


@dataclass(frozen=True)
class PlannedStep:
    index: int
    step: int
    cycle: int
    speed_kmh: float
    rotations: int
    end_rotation: int
    """Cumulative count at which the step ends."""


def schedule(program: TestProgram) -> list[PlannedStep]:
    """The steps as the PLC runs them, up to the count limit."""
    out: list[PlannedStep] = []
    done, limit = 0, program.count_limit
    for cycle in range(1, program.cycles + 1):
        for k, st in enumerate(program.steps, start=1):
            last = cycle == program.cycles and k == len(program.steps)
            n = limit - done if last else min(st.rotations, limit - done)
            if n <= 0:
                return out
            done += n
            out.append(PlannedStep(len(out), k, cycle, st.speed_kmh, n, done))
    return out


@dataclass
class StepResult:
    planned: PlannedStep
    tally: Tally
    t_start_s: float
    t_end_s: float
    steady: str = "transient"
    """periodic | stationary | transient (the step ended during its ramp) | simulated (every revolution:
    no shortcut asked, or none found before the step ended)."""
    period: int = 0
    resolves: int = 0
    """Times the fast periodic response was solved again as the slow damper temperature moved (fade)."""
    simulated_revolutions: float = 0.0
    repeated_revolutions: int = 0
    block_angle: list[float] = field(default_factory=list)
    """Drum angle [°, growing from the block's start; mod 360 the angle on the drum] of the traced block."""
    block_travel_m: list[float] = field(default_factory=list)
    block_road_m: list[float] = field(default_factory=list)
    """Road height under the wheel [m]: where the cams are."""
    block_channels: np.ndarray = field(default_factory=lambda: np.empty((0, len(CHANNELS))))
    """The last period's CHANNELS, every integrator step (the time history an export writes)."""


@dataclass
class LifeResult:
    program: TestProgram
    settings: LifeSettings
    steps: list[StepResult]
    total: Tally
    thermal: ThermalRecord
    cooling_s: float
    shortcut: bool
    wall_s: float
    rev_times: tuple[np.ndarray, np.ndarray]
    """(t_s, revolutions) at segment ends: where in the program a time falls."""

    def revolution_at(self, t_s: float) -> float:
        return float(np.interp(t_s, *self.rev_times))

    def step_at(self, t_s: float) -> StepResult | None:
        for s in self.steps:
            if s.t_start_s <= t_s <= s.t_end_s:
                return s
        return None


def periodic_after(states: list[np.ndarray], conv: Convergence) -> int:
    """The shortest period (in revolutions) the boundary states already repeat with, or 0."""
    tol = np.array([conv.tol_x_m, conv.tol_v_m_per_s, conv.tol_x_m, conv.tol_v_m_per_s, conv.tol_force_N])
    for k in range(1, conv.max_period + 1):
        if len(states) < k + conv.consecutive:
            break
        if all(np.all(np.abs(states[-1 - j] - states[-1 - j - k]) <= tol) for j in range(conv.consecutive)):
            return k
    return 0


class LifeRun:
    """One program on one run file; `execute()` gives the `LifeResult`."""

    def __init__(self, run: RunConfig, program: TestProgram, settings: LifeSettings | None = None,
                 shortcut: bool = True, perturb: np.random.Generator | None = None) -> None:
        self.settings = settings or LifeSettings()
        self.program = program
        self.shortcut = shortcut
        self.perturb = perturb
        """Nudges every step's entry state (an ensemble member); None: the nominal run."""
        self.mech = Mechanics(run, self.settings, slow_fade=shortcut)
        self.thermal = ThermalModel(self.settings)
        self._fine = max(1, int(round(self.settings.thermal_step_s / self.settings.dt_s)))
        self._road_nm = 0.0
        self._t_marks = [0.0]
        self._rev_marks = [0.0]

    # --- feeding the slow states ------------------------------------------------
    def _heat(self, seg: Segment, s: Summary) -> None:
        """Hand the segment's heat to the thermal model in short slices of the actual signal.

        The motor's copper losses follow the squared load, with the road torque lagged
        as the bench's plant lags it; `s.motor_heat_w` keeps the segment's mean.
        """
        rows, w = seg.rows, seg.weights_s
        n = rows.shape[0]
        if n == 0:
            return
        starts = np.arange(0, n, self._fine)
        h = np.add.reduceat(w, starts)
        e = rows[:, qc.O_E_DAMP] + rows[:, qc.O_E_FRIC]
        p_damper = np.diff(np.append(e[starts], e[0] + s.energy_damper_J + s.energy_friction_J)) / h
        fx = np.add.reduceat(rows[:, qc.O_TIRE_FX] * w, starts) / h
        v = seg.mean_speed_m_per_s + seg.accel_m_per_s2 * (np.cumsum(h) - 0.5 * h - 0.5 * seg.duration_s)
        th, mech, tau = self.settings.thermal, self.mech, self.settings.road_torque_tau_s
        idle = th.motor_idle_W if seg.turning else 0.0
        heat = 0.0
        for k in range(starts.size):
            road = float(fx[k]) * mech.radius / mech.n_gear if v[k] > 0.0 else 0.0
            self._road_nm += (1.0 - math.exp(-h[k] / tau)) * (road - self._road_nm) if tau > 0 else road - self._road_nm
            torque = mech.motor_torque(float(v[k]), seg.accel_m_per_s2) + self._road_nm
            p_motor = idle + th.motor_copper_W_per_Nm2 * torque * torque
            heat += p_motor * h[k]
            self.thermal.advance(float(h[k]), float(p_damper[k]), p_motor)
        s.motor_heat_w = heat / seg.duration_s

    def _take(self, seg: Segment, step: StepResult) -> Summary:
        s = summarize(seg, self.settings)
        step.tally.add(s)
        step.simulated_revolutions += seg.revolutions
        if self.mech.fade is not None:
            self.mech.fade_note(seg.energy_damper_J, seg.duration_s, self.settings.convergence.fade_step_K)
        self._heat(seg, s)
        self._mark()
        return s

    def _mark(self) -> None:
        self._t_marks.append(self.thermal.t_s)
        self._rev_marks.append(self.mech.angle / TWO_PI)

    # --- one step -----------------------------------------------------------------
    def _run_step(self, ps: PlannedStep) -> StepResult:
        mech, conv = self.mech, self.settings.convergence
        step = StepResult(ps, Tally(self.settings), self.thermal.t_s, self.thermal.t_s)
        end_angle = ps.end_rotation * TWO_PI
        if self.perturb is not None:
            e = self.settings.ensemble
            scale = np.array([e.perturb_x_m, e.perturb_v_m_per_s, e.perturb_x_m, e.perturb_v_m_per_s])
            mech.y[list(STATE[:4])] += scale * self.perturb.uniform(-1.0, 1.0, 4)
        v = mech.surface_speed(ps.speed_kmh)
        seg = mech.ramp(v, end_angle)
        if seg is not None:
            self._take(seg, step)
        if mech.speed == v and mech.angle < end_angle - ANGLE_EPS:
            states = [mech.state()]
            recent: deque[tuple[Summary, Segment]] = deque(maxlen=max(conv.max_period, conv.sample_revolutions))
            revs, moves = 0, mech.fade_moves
            while mech.angle + TWO_PI <= end_angle + ANGLE_EPS:
                seg = mech.revolution()
                recent.append((self._take(seg, step), seg))
                revs += 1
                if mech.fade_moves != moves:  # the slow temperature moved: converge again from here
                    states, moves = [], mech.fade_moves
                    step.resolves += 1
                states.append(mech.state())
                if not self.shortcut:
                    continue
                k = periodic_after(states, conv)
                kind = "periodic"
                if not k and revs >= conv.max_revolutions:
                    k, kind = conv.sample_revolutions, "stationary"
                if k:
                    if not step.period or kind == "stationary":
                        step.steady, step.period = kind, k
                    if self._repeat(step, list(recent)[-k:], end_angle):
                        break
                    # the slow temperature moved: re-solve the fast response from where it stands
                    step.resolves += 1
                    states, revs, moves = [mech.state()], 0, mech.fade_moves
            if revs and not step.period:
                step.steady = "simulated"  # whole revolutions at speed, and no period found in them
            while mech.angle + TWO_PI <= end_angle + ANGLE_EPS:
                self._take(mech.revolution(), step)
            fraction = (end_angle - mech.angle) / TWO_PI
            if fraction > ANGLE_EPS:
                self._take(mech.revolution(fraction), step)
            if recent:
                self._trace(step, [seg for _, seg in recent][-max(step.period, 1):])
        step.t_end_s = self.thermal.t_s
        return step

    def _repeat(self, step: StepResult, block: list[tuple[Summary, Segment]], end_angle: float) -> bool:
        """The last `len(block)` revolutions stand for the whole periods left in the step (True), or,
        with a temperature fade, for as many as keep the damper temperature within
        `convergence.fade_step_K` (False: the fast response must be solved again there)."""
        k = len(block)
        whole = int(math.floor((end_angle - self.mech.angle) / TWO_PI + ANGLE_EPS))
        q = whole // k
        if q <= 0:
            return True
        summary = join([s for s, _ in block], self.settings)
        done = True
        if self.mech.fade is not None:
            self.mech.fade_settle()
            q_fade = self.mech.fade_blocks(summary.energy_damper_J, summary.duration_s,
                                           self.settings.convergence.fade_step_K)
            if q_fade < q:
                q, done = max(q_fade, 1), False
            self.mech.fade_advance(summary.energy_damper_J, summary.duration_s, q)
        step.tally.add(summary, q)
        step.repeated_revolutions += q * k
        self.thermal.advance(q * summary.duration_s, summary.damper_heat_w, summary.motor_heat_w)
        self.mech.angle += q * k * TWO_PI
        self._mark()
        return done

    @staticmethod
    def _trace(step: StepResult, segs: list[Segment]) -> None:
        """Travel over the drum angle of the step's last (converged) period, for the plots.

        The angle is the drum's own (0 where the cams' s is 0), so steps at different
        speeds line up over the same cams.
        """
        step.block_channels = np.concatenate([s.rows[:, list(CHANNELS.values())] for s in segs])
        travel = np.concatenate([s.rows[:, qc.O_TRAVEL] for s in segs])
        road = np.concatenate([s.rows[:, qc.O_ROAD] for s in segs])
        stride = max(1, travel.size // BLOCK_TRACE_POINTS)
        revs = sum(s.revolutions for s in segs)
        start = math.degrees(math.fmod(segs[0].angle_start_rad, TWO_PI))
        step.block_angle = (start + np.linspace(0.0, 360.0 * revs, travel.size, endpoint=False))[::stride].tolist()
        step.block_travel_m = travel[::stride].tolist()
        step.block_road_m = road[::stride].tolist()

    # --- the program ----------------------------------------------------------------
    def execute(self) -> LifeResult:
        wall0 = time.perf_counter()
        steps = [self._run_step(ps) for ps in schedule(self.program)]
        # the count limit stops the drum: the coast-down is part of the load too
        stop = StepResult(PlannedStep(len(steps), 0, 0, 0.0, 0, steps[-1].planned.end_rotation if steps else 0),
                          Tally(self.settings), self.thermal.t_s, 0.0, steady="stop")
        seg = self.mech.ramp(0.0)
        if seg is not None:
            self._take(seg, stop)
        stop.t_end_s = self.thermal.t_s
        total = Tally(self.settings)
        for s in steps + [stop]:
            total.merge(s.tally)
        self.thermal.motor_fan = False
        return LifeResult(self.program, self.settings, steps + [stop], total, self.thermal.finish(),
                          self.thermal.cooling_s, self.shortcut, time.perf_counter() - wall0,
                          (np.array(self._t_marks), np.array(self._rev_marks)))


def run_life(run: RunConfig, program: TestProgram, settings: LifeSettings | None = None,
             shortcut: bool = True) -> LifeResult:
    """Simulate `program` on `run` (with the steady-state shortcut unless `shortcut=False`)."""
    if not program.steps:
        raise LifeError("program: has no steps")
    return LifeRun(run, program, settings, shortcut).execute()


@dataclass
class EnsembleResult:
    """The nominal run and the members that entered every step from nudged states."""

    nominal: LifeResult
    members: list[LifeResult]
    wall_s: float

    @property
    def all(self) -> list[LifeResult]:
        return [self.nominal, *self.members]


def run_ensemble(run: RunConfig, program: TestProgram, settings: LifeSettings | None = None,
                 shortcut: bool = True) -> EnsembleResult:
    """`program` run nominally and by `settings.ensemble.members` runs with nudged step entries.

    Each member carries its own state through the whole program, so a step's
    transient starts from that member's end of the previous step: the ensemble of
    transients starts from the ensemble of the previous step's states.
    """
    settings = settings or LifeSettings()
    wall0 = time.perf_counter()
    nominal = run_life(run, program, settings, shortcut)
    e = settings.ensemble
    seeds = np.random.SeedSequence(e.seed).spawn(e.members)
    members: list[LifeResult] = []
    for k, sd in enumerate(seeds):
        if k == e.screen_members and shortcut and all(_agree(nominal, m, e) for m in members):
            break  # the screen found every step periodic and insensitive: more members would agree too
        members.append(LifeRun(run, program, settings, shortcut, np.random.default_rng(sd)).execute())
    return EnsembleResult(nominal, members, time.perf_counter() - wall0)


def _agree(a: LifeResult, b: LifeResult, e) -> bool:
    """Every step of both periodic (or a ramp) with the same period, peaks and energy within the spreads."""
    for sa, sb in zip(a.steps, b.steps):
        if sa.steady != sb.steady or sa.period != sb.period or sa.steady not in ("periodic", "transient", "stop"):
            return False
        if abs(sa.tally.peak_compression_m - sb.tally.peak_compression_m) > e.spread_peak_m:
            return False
        ea, eb = sa.tally.energy_damper_J, sb.tally.energy_damper_J
        if abs(ea - eb) > e.spread_rel * max(abs(ea), abs(eb), 1e-12):
            return False
    return True
