"""An independent reference for `camdrum life`: the whole test stepped through, nothing compressed.

Written apart from the life engine (it uses none of `life.mechanics`, `life.tally`,
`life.fatigue` or `life.steady`): only the plant's kernel, called in fixed chunks
of `chunk_s` at a constant drum speed, with its own program schedule and drive
ramp. Every sample of travel is kept for peaks and bottoming; the spring and damper
forces of the whole test are reduced to their reversals and counted by `rainflow`
once, over the whole history; damage is Miner's sum on the settings' S–N lines.
The damper's temperature fade, where the run has one, is integrated by the kernel
itself, continuously. The bench's heat network and interlock are not modelled here
(the figures compared are the mechanical ones).

`ramp_s_per_50hz` perturbs the entry of every step the way a real bench's drive
does (the issue's 5.0 against 5.0001 s): the reference for chaotic steps is the
spread of such runs, not one of them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import rainflow

from drive_sim.plant import quarter_car as qc
from drive_sim.plant.config import RunConfig
from drive_sim.plant.params import initial_state, pack
from life.settings import LifeSettings, SNCurve
from networks.program_file import TestProgram
from rig.constants import SUPPLY_HZ_PER_DRUM_HZ


@dataclass
class Reference:
    damage_spring: float
    damage_damper: float
    peak_compression_m: float
    bottoming_events: int
    energy_damper_J: float
    rotations: float
    duration_s: float


def _reversals(x: np.ndarray) -> np.ndarray:
    """First point, every local extremum, last point (flat runs collapsed)."""
    x = x[np.concatenate(([True], x[1:] != x[:-1]))]
    if x.size < 3:
        return x
    d = np.sign(np.diff(x))
    keep = np.concatenate(([True], d[1:] != d[:-1], [True]))
    return x[keep]


def _miner(points: np.ndarray, sn: SNCurve) -> float:
    """Σ count·(range/S_ref)^m / N_ref over the rainflow cycles of the whole history."""
    total = 0.0
    for rng, count in rainflow.count_cycles(points.tolist()):
        total += count * (rng / sn.ref_range_N) ** sn.slope
    return total / sn.ref_cycles


def reference(run: RunConfig, program: TestProgram, settings: LifeSettings | None = None,
              ramp_s_per_50hz: float | None = None, chunk_s: float = 1e-3) -> Reference:
    """The program on `run`, every integrator step simulated (see the module's text)."""
    settings = settings or LifeSettings()
    packed = pack(run)
    p = packed.p.copy()
    rest = packed.args()[1:]
    y, jprev = initial_state(packed)
    dt_ns = int(round(settings.dt_s * 1e9))
    n_chunk = max(1, int(round(chunk_s / settings.dt_s)))
    radius, circ = float(p[qc.P_DRUM_R]), float(p[qc.P_CIRC])
    factor = run.effects.speed_error.factor if run.effects.speed_error is not None else 1.0
    up = 50.0 / (ramp_s_per_50hz or settings.drive.accel_s_per_50hz) / SUPPLY_HZ_PER_DRUM_HZ * circ
    down = 50.0 / (settings.drive.decel_s_per_50hz if ramp_s_per_50hz is None else ramp_s_per_50hz) \
        / SUPPLY_HZ_PER_DRUM_HZ * circ
    h = n_chunk * settings.dt_s

    # the PLC's schedule: cumulative counts, the last step of the last pass to the count limit
    targets, done = [], 0
    for cycle in range(program.cycles):
        for k, st in enumerate(program.steps):
            last = cycle == program.cycles - 1 and k == len(program.steps) - 1
            n = program.count_limit - done if last else min(st.rotations, program.count_limit - done)
            if n <= 0:
                break
            done += n
            targets.append((st.speed_kmh / 3.6 * factor, done))

    travel, spring, damper = [], [], []
    angle, v, t = 0.0, 0.0, 0.0

    def chunk(v_mean: float, n: int) -> None:
        nonlocal angle, t
        rows = np.empty((n, qc.O_SIZE))
        p[qc.P_V_ROAD] = v_mean
        p[qc.P_S_START] = math.fmod(angle, 2 * math.pi) * radius
        qc.integrate(y, p, *rest, jprev, 0, n, dt_ns, 1, rows)
        travel.append(rows[:, qc.O_TRAVEL].copy())
        spring.append(_reversals(rows[:, qc.O_SPRING_F]))
        damper.append(_reversals(rows[:, qc.O_DAMPER_F]))
        angle += v_mean * n * settings.dt_s / radius
        t += n * settings.dt_s

    for v_step, end_count in targets + [(0.0, math.inf)]:
        while True:
            if v_step == 0.0 and v == 0.0:
                break
            end = end_count * 2 * math.pi
            if end_count != math.inf and angle >= end - 1e-12:
                break
            if v == v_step:  # at speed: long calls, the last one just reaching the step's count
                n = min(50 * n_chunk, max(1, math.ceil((end - angle) * radius / v / settings.dt_s - 1e-9)))
                chunk(v, n)
                continue
            rate = up if v_step > v else down
            v_next = v_step if abs(v_step - v) <= rate * h else v + math.copysign(rate * h, v_step - v)
            chunk(0.5 * (v + v_next), n_chunk)
            v = v_next
    x = np.concatenate(travel)
    thr = settings.bottoming_travel_m
    fs, fd = _reversals(np.concatenate(spring)), _reversals(np.concatenate(damper))
    return Reference(damage_spring=_miner(fs, settings.fatigue.spring), damage_damper=_miner(fd, settings.fatigue.damper),
                     peak_compression_m=float(x.max()),
                     bottoming_events=int(np.count_nonzero((x[:-1] < thr) & (x[1:] >= thr))),
                     energy_damper_J=float(y[qc.Y_E_DAMP]), rotations=angle / (2 * math.pi), duration_s=t)
