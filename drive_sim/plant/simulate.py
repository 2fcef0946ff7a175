"""Simulate a run: the one entry point for the command line, the discovery and the tests.

`simulate(run, duration_s)` integrates the kernel in chunks. Without `out` the
whole time series comes back in a `SimResult`; with `out` each chunk is written
to CSV (or Parquet when the name ends in .parquet and pyarrow is installed) as it
is produced, so memory stays flat however long the run, and the result carries
only the summary.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drive_sim.plant import quarter_car as qc
from drive_sim.plant.config import Effects, RunConfig
from drive_sim.plant.params import Packed, initial_state, pack
from drive_sim.plant.rigs import rig_geometry

DEFAULT_DT_S = 1e-4
"""0.1 ms: the convergence study (tests/plant) shows < 1 % change in peak travel on halving it."""
CHUNK_STEPS = 50_000

COLUMNS = ("t_s", "travel_m", "sprung_m", "unsprung_m", "sprung_v_m_per_s", "unsprung_v_m_per_s",
           "damper_velocity_m_per_s", "damper_force_N", "spring_force_N", "suspension_force_N",
           "tire_force_N", "contact", "road_m", "drum_angle_rad", "tire_fx_N",
           "energy_damper_J", "energy_tire_J", "energy_friction_J", "oil_temperature_C",
           "travel_true_m")
_CHANNEL = {"sprung_m": qc.O_X1, "unsprung_m": qc.O_X2, "sprung_v_m_per_s": qc.O_V1,
            "unsprung_v_m_per_s": qc.O_V2, "damper_velocity_m_per_s": qc.O_TRAVEL_V,
            "damper_force_N": qc.O_DAMPER_F, "spring_force_N": qc.O_SPRING_F,
            "suspension_force_N": qc.O_SUSP_F, "tire_force_N": qc.O_TIRE_F, "contact": qc.O_CONTACT,
            "road_m": qc.O_ROAD, "tire_fx_N": qc.O_TIRE_FX, "energy_damper_J": qc.O_E_DAMP,
            "energy_tire_J": qc.O_E_TIRE, "energy_friction_J": qc.O_E_FRIC,
            "oil_temperature_C": qc.O_TEMP, "travel_true_m": qc.O_TRAVEL}


@dataclass(frozen=True)
class MeasuredInputs:
    """Columns of a recording that drive a run (its `base` and `forces`), on a uniform grid.

    Sample i is at simulated time t0_s + i·dt_s; before the first sample the inputs hold
    their first value (the rig waits at rest), after the last their last one.
    """

    t0_s: float
    dt_s: float
    columns: dict[str, np.ndarray]

    def table(self, run: RunConfig) -> np.ndarray:
        """(n, 3): base height [m], its rate [m/s] (central differences), summed force [N]."""
        n = len(next(iter(self.columns.values())))
        ext = np.zeros((n, 3))
        for need in ([run.base.column] if run.base is not None else []) + [f.column for f in run.forces]:
            if need not in self.columns:
                raise ValueError(f"the run uses column {need!r}, which the recording does not have "
                                 f"(it has {sorted(self.columns)})")
        if run.base is not None:
            w = np.asarray(self.columns[run.base.column], dtype=float)
            ext[:, qc.EXT_W] = w
            ext[:, qc.EXT_DW] = np.gradient(w, self.dt_s) if n > 1 else 0.0
        for f in run.forces:
            ext[:, qc.EXT_F] += f.gain_N * np.asarray(self.columns[f.column], dtype=float)
        return ext


@dataclass
class Summary:
    """Figures of a whole run, kept incrementally (so they exist for streamed runs too)."""

    peak_compression_m: float = -math.inf
    peak_rebound_m: float = math.inf
    peak_tire_force_N: float = -math.inf
    min_tire_force_N: float = math.inf
    airborne_s: float = 0.0
    energy_dissipated_J: float = 0.0

    @property
    def travel_used_m(self) -> float:
        return self.peak_compression_m - self.peak_rebound_m

    def update(self, rows: np.ndarray, travel: np.ndarray, dt_out: float) -> None:
        if rows.shape[0] == 0:
            return
        self.peak_compression_m = max(self.peak_compression_m, float(travel.max()))
        self.peak_rebound_m = min(self.peak_rebound_m, float(travel.min()))
        f = rows[:, qc.O_TIRE_F]
        self.peak_tire_force_N = max(self.peak_tire_force_N, float(f.max()))
        self.min_tire_force_N = min(self.min_tire_force_N, float(f.min()))
        self.airborne_s += float((rows[:, qc.O_CONTACT] == 0.0).sum()) * dt_out
        last = rows[-1]
        self.energy_dissipated_J = float(last[qc.O_E_DAMP] + last[qc.O_E_TIRE] + last[qc.O_E_FRIC])

    def as_dict(self) -> dict[str, float]:
        return {"peak_compression_m": self.peak_compression_m, "peak_rebound_m": self.peak_rebound_m,
                "travel_used_m": self.travel_used_m, "peak_tire_force_N": self.peak_tire_force_N,
                "min_tire_force_N": self.min_tire_force_N, "airborne_s": self.airborne_s,
                "energy_dissipated_J": self.energy_dissipated_J}


@dataclass
class SimResult:
    """Time series of one run (empty arrays when streamed to `path`), with the parameters used.

    travel: suspension travel [m], compression positive, as the sensor sees it
    (after `sensor_lag` if that effect is on; `travel_true` without it).
    sprung / unsprung: x1 / x2 [m] from equilibrium, up positive. tire_force: [N] from
    equilibrium (−N_eq = no load). contact: 1 touching, 0 airborne. damper_velocity:
    travel rate [m/s]. energy_dissipated: cumulative damper + tire + friction [J].
    """

    t: np.ndarray
    travel: np.ndarray
    travel_true: np.ndarray
    sprung: np.ndarray
    unsprung: np.ndarray
    sprung_velocity: np.ndarray
    unsprung_velocity: np.ndarray
    tire_force: np.ndarray
    contact: np.ndarray
    damper_velocity: np.ndarray
    damper_force: np.ndarray
    spring_force: np.ndarray
    suspension_force: np.ndarray
    road: np.ndarray
    drum_angle: np.ndarray
    tire_fx: np.ndarray
    energy_damper: np.ndarray
    energy_tire: np.ndarray
    energy_friction: np.ndarray
    oil_temperature: np.ndarray
    params: dict[str, float]
    run: RunConfig
    effects: Effects
    dt_s: float
    summary: Summary = field(default_factory=Summary)
    path: Path | None = None

    @property
    def energy_dissipated(self) -> np.ndarray:
        return self.energy_damper + self.energy_tire + self.energy_friction

    @property
    def n_eq(self) -> float:
        return self.params["n_eq"]


class _Writer:
    """Appends chunks to CSV, or to Parquet when asked and pyarrow is present."""

    def __init__(self, path: Path):
        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)
        self._parquet = None
        if path.suffix == ".parquet":
            try:
                import pyarrow as pa
                import pyarrow.parquet as pq
            except ImportError:
                raise ValueError(f"{path}: writing Parquet needs pyarrow (not installed); use .csv") from None
            self._pa = pa
            self._parquet = pq.ParquetWriter(str(path), pa.schema([(c, pa.float64()) for c in COLUMNS]))
        else:
            self._file = path.open("w", newline="")
            csv.writer(self._file).writerow(COLUMNS)

    def write(self, table: np.ndarray) -> None:
        if self._parquet is not None:
            self._parquet.write_table(self._pa.table({c: table[:, i] for i, c in enumerate(COLUMNS)}))
        else:
            np.savetxt(self._file, table, delimiter=",", fmt="%.9g")

    def close(self) -> None:
        if self._parquet is not None:
            self._parquet.close()
        else:
            self._file.close()


def _table(rows: np.ndarray, t: np.ndarray, travel: np.ndarray, packed: Packed) -> np.ndarray:
    cols = []
    for name in COLUMNS:
        if name == "t_s":
            cols.append(t)
        elif name == "travel_m":
            cols.append(travel)
        elif name == "drum_angle_rad":
            p = packed.p
            cols.append((p[qc.P_S_START] + p[qc.P_V_ROAD] * t) / p[qc.P_DRUM_R])
        else:
            cols.append(rows[:, _CHANNEL[name]])
    return np.column_stack(cols)


def simulate(run: RunConfig, duration_s: float, dt_s: float | None = None, start_angle: float = 0.0,
             effects: Effects | dict | None = None, out: str | Path | None = None,
             initial: tuple[float, float, float, float] | None = None,
             output_rate_hz: float | None = None, inputs: MeasuredInputs | None = None) -> SimResult:
    """Simulate `run` for `duration_s` [s] from static equilibrium (or `initial`).

    dt_s: integrator step [s] (default 0.1 ms); start_angle: drum angle at t = 0 [rad]
    (the arc position under the wheel is R·angle); effects: the discovery's terms on
    top of the run file's own `effects`, as an `Effects` or a dict {id: {param: value}};
    out: stream to this CSV/Parquet file instead of keeping the arrays; initial:
    (x1, v1, x2, v2) [m, m/s]; output_rate_hz: record at this rate (default every step);
    inputs: the measured columns a run with `base` or `forces` needs (a base run starts at
    rest on the base's first height).
    """
    if isinstance(effects, dict):
        effects = Effects.model_validate(effects)
    if duration_s <= 0:
        raise ValueError(f"duration_s must be > 0, got {duration_s}")
    dt_ns = int(round((dt_s or DEFAULT_DT_S) * 1e9))
    if dt_ns <= 0:
        raise ValueError(f"dt_s must be ≥ 1 ns, got {dt_s}")
    every = 1 if output_rate_hz is None else max(1, int(round(1e9 / output_rate_hz / dt_ns)))
    n_steps = int(round(duration_s * 1e9 / dt_ns))
    n_steps -= n_steps % every
    packed = pack(run, effects, start_angle_rad=start_angle)
    if run.base is not None or run.forces:
        if inputs is None:
            raise ValueError("this run is driven by measured columns (base/forces): pass inputs=MeasuredInputs(...)")
        ext = inputs.table(run)
        packed = packed.with_inputs(ext, inputs.t0_s, inputs.dt_s)
        if run.base is not None and initial is None:
            w0 = float(ext[0, qc.EXT_W])
            initial = (w0, 0.0, w0, 0.0)
    y, jprev = initial_state(packed, *(initial or (0.0, 0.0, 0.0, 0.0)))
    dt_out = dt_ns * every * 1e-9
    lag_zi = None
    if packed.sensor_lag_s > 0.0:
        # Imported here: scipy.signal takes seconds to import, and few runs have a sensor lag.
        from scipy.signal import lfilter

        a = math.exp(-dt_out / packed.sensor_lag_s)
        lag_b, lag_a = np.array([1.0 - a]), np.array([1.0, -a])
        u0 = rig_geometry(int(packed.p[qc.P_RIG]), packed.geo, y[qc.Y_X1], y[qc.Y_X2])[0]
        lag_zi = np.array([a * u0])  # the sensor starts settled at the initial travel

    writer = _Writer(Path(out)) if out is not None else None
    kept: list[np.ndarray] = []
    summary = Summary()
    chunk = max(every, CHUNK_STEPS - CHUNK_STEPS % every)
    try:
        for step0 in range(0, n_steps, chunk):
            steps = min(chunk, n_steps - step0)
            rows = np.empty((steps // every, qc.O_SIZE))
            qc.integrate(y, *packed.args(), jprev, step0, steps, dt_ns, every, rows)
            t = (step0 + np.arange(rows.shape[0]) * every) * dt_ns * 1e-9
            travel = rows[:, qc.O_TRAVEL]
            if lag_zi is not None:
                travel, lag_zi = lfilter(lag_b, lag_a, travel, zi=lag_zi)
            summary.update(rows, travel, dt_out)
            table = _table(rows, t, travel, packed)
            if writer is not None:
                writer.write(table)
            else:
                kept.append(table)
    finally:
        if writer is not None:
            writer.close()
    data = np.vstack(kept) if kept else np.empty((0, len(COLUMNS)))
    col = {name: data[:, i] for i, name in enumerate(COLUMNS)}
    return SimResult(
        t=col["t_s"], travel=col["travel_m"], travel_true=col["travel_true_m"],
        sprung=col["sprung_m"], unsprung=col["unsprung_m"],
        sprung_velocity=col["sprung_v_m_per_s"], unsprung_velocity=col["unsprung_v_m_per_s"],
        tire_force=col["tire_force_N"], contact=col["contact"],
        damper_velocity=col["damper_velocity_m_per_s"], damper_force=col["damper_force_N"],
        spring_force=col["spring_force_N"], suspension_force=col["suspension_force_N"],
        road=col["road_m"], drum_angle=col["drum_angle_rad"], tire_fx=col["tire_fx_N"],
        energy_damper=col["energy_damper_J"], energy_tire=col["energy_tire_J"],
        energy_friction=col["energy_friction_J"], oil_temperature=col["oil_temperature_C"],
        params=packed.named(), run=run, effects=packed.effects, dt_s=dt_ns * 1e-9,
        summary=summary, path=Path(out) if out is not None else None)
