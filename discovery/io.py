"""Reading measured recordings: suspension runs and damper dyno sheets, as they come.

A column header names a quantity and its unit, either as a suffix (`travel_m`,
`time_s`) or in brackets (`Force (N)`, `Displacement (mm)`). Every value is
converted to SI on reading, time to integer nanoseconds. Columns the tool has
no use for (raw voltages, say) are kept out of the way, not rejected.

A recording with a force and a displacement column and no run file is a dyno
recording; its motor run-up and stop are found and trimmed (`trim_steady`).
"""
from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

import numpy as np
from scipy.ndimage import maximum_filter1d

from .signals import filtered_derivative


class DataError(ValueError):
    """A recording or run file that cannot be used; names the file, line and column."""

    def __init__(self, path: str | Path, message: str, line: int | None = None, column: str | None = None):
        self.path, self.line, self.column = str(path), line, column
        where = self.path + (f", line {line}" if line is not None else "") + (f", column {column!r}" if column else "")
        super().__init__(f"{where}: {message}")


# quantity -> (SI unit name, {unit spelling: factor to SI})
_QUANTITIES: dict[str, tuple[str, dict[str, float]]] = {
    "time": ("s", {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}),
    "travel": ("m", {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "in": 0.0254}),
    "sprung": ("m", {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "in": 0.0254}),
    "unsprung": ("m", {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "in": 0.0254}),
    "displacement": ("m", {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "in": 0.0254}),
    "force": ("N", {"n": 1.0, "kn": 1e3, "lbf": 4.4482216}),
    "velocity": ("m/s", {"m/s": 1.0, "mm/s": 1e-3, "in/s": 0.0254}),
    "temperature": ("degC", {"c": 0.0, "degc": 0.0, "°c": 0.0, "k": -273.15}),
}
_RUN_CHANNELS = ("travel", "sprung", "unsprung")
_HEADER = re.compile(r"^\s*(?P<name>[A-Za-z][A-Za-z0-9 ]*?)\s*(?:\((?P<unit>[^)]*)\)|_(?P<suffix>[A-Za-z/°]+))?\s*$")


@dataclass
class Recording:
    """One measured file, in SI units. `t_ns` starts wherever the recorder started."""

    path: str
    kind: str
    """'run' (suspension run) or 'dyno' (damper dynamometer)."""
    t_ns: np.ndarray
    channels: dict[str, np.ndarray]
    """travel/sprung/unsprung [m] for runs; force [N], displacement [m], temperature [degC] for dyno."""
    conditions: dict[str, float | str] = field(default_factory=dict)
    """Test conditions from the sidecar YAML, else from the file name (dyno: setting, speed_m_per_s,
    gas_pressure_Pa, cycles, heat_gun, trial)."""
    first_line: int = 2
    """File line of the first sample kept (after trimming), for messages."""
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    """Every other numeric column, by its header (SI when its unit suffix is a length or force):
    inputs a run file can name (base, forces) and channels the residual is checked against."""

    @property
    def t(self) -> np.ndarray:
        """Time [s] from the first sample, as float for the numerics."""
        return (self.t_ns - self.t_ns[0]) * 1e-9

    @property
    def rate_hz(self) -> float:
        return 1e9 / float(np.median(np.diff(self.t_ns)))

    def slice(self, i0: int, i1: int) -> Recording:
        return Recording(self.path, self.kind, self.t_ns[i0:i1], {k: v[i0:i1] for k, v in self.channels.items()},
                         dict(self.conditions), self.first_line + i0, {k: v[i0:i1] for k, v in self.extra.items()})


def _name_unit(name: str) -> tuple[str, str] | None:
    """(name, unit) of a header cell as written (`Force (N)`, `travel_m`), lower case; None if it is neither form."""
    m = _HEADER.match(name)
    if not m:
        return None
    unit = m.group("unit") or m.group("suffix") or ""
    return m.group("name").strip().lower().replace(" ", "_"), unit.strip().lower()


def _parse_header(path: Path, name: str) -> tuple[str, str] | None:
    """(quantity, unit) of a header cell, or None for a column the tool does not use."""
    cell = _name_unit(name)
    if cell is None:
        return None
    base, unit = cell
    if base == "timestamp":
        return ("timestamp", "iso")
    if base == "t":
        base = "time"  # the plant's own CSV output (`t_s`)
    if base not in _QUANTITIES:
        # `travel_velocity_m_s`-like or voltage columns: not ours
        return None
    si, units = _QUANTITIES[base]
    if unit == "v" and base != "velocity":
        return None  # raw transducer voltage beside the calibrated column
    if not unit:
        raise DataError(path, f"column {name!r} has no unit; expected one of {sorted(units)} (e.g. '{base}_{si}')", 1, name)
    if unit not in units:
        raise DataError(path, f"unit {unit!r} does not fit quantity {base!r}; expected one of {sorted(units)}", 1, name)
    return (base, unit)


def _to_si(base: str, unit: str, values: np.ndarray) -> np.ndarray:
    factor = _QUANTITIES[base][1][unit]
    if base == "temperature":
        return values + factor  # an offset, not a factor: K -> degC
    return values * factor


def _iso_ns(path: Path, line: int, column: str, text: str) -> int:
    try:
        stamp = datetime.fromisoformat(text.strip())
    except ValueError as exc:
        raise DataError(path, f"not an ISO date-time: {text!r}", line, column) from exc
    # whole microseconds: an integer count avoids float rounding of epoch seconds
    return (int(stamp.replace(tzinfo=None).timestamp()) * 1_000_000 + stamp.microsecond) * 1000


_DYNO_NAME = re.compile(r"_s(?P<speed>\d+(?:\.\d+)?)_n(?P<cycles>\d+)_(?P<psi>\d+(?:\.\d+)?)psi(?P<heat>_with_heat_gun)?", re.IGNORECASE)


def conditions_from_name(name: str) -> dict[str, float]:
    """Test conditions in a dyno file name `t<trial>_<valving>_s<in/s>_n<cycles>_<psi>psi[_with_heat_gun]`."""
    m = _DYNO_NAME.search(name)
    if not m:
        return {}
    out = {
        "speed_m_per_s": float(m.group("speed")) * 0.0254,
        "cycles": float(m.group("cycles")),
        "gas_pressure_Pa": float(m.group("psi")) * 6894.757,
        "heat_gun": 1.0 if m.group("heat") else 0.0,
    }
    trial = re.match(r"t(\d+)_(.*?)_s\d", name)
    if trial:
        out["trial"] = float(trial.group(1))
    return out


def valving_of(name: str) -> str:
    """The valving settings in a dyno file name (`1_1_18_18`), or '' when the name has none (fallback of `setting`)."""
    m = re.match(r"t\d+_(.*?)_s\d", Path(name).name)
    return m.group(1) if m else ""


def read_recording(path: str | Path, kind: str | None = None, sidecar=None) -> Recording:
    """Read a CSV recording. `kind` None: a force+displacement file is 'dyno', otherwise 'run'.

    `sidecar` (conditions.Sidecar) renames headers and gives the file's test conditions.
    Raises DataError naming file, line and column for: unreadable numbers, a missing
    time column, missing channels, units that do not fit, time that does not increase.
    """
    path = Path(path)
    renames = sidecar.columns if sidecar is not None else {}
    try:
        with path.open(newline="", encoding="utf-8-sig") as fh:
            rows = list(csv.reader(fh))
    except OSError as exc:
        raise DataError(path, f"cannot read: {exc.strerror}") from exc
    if not rows:
        raise DataError(path, "empty file; expected a header row and samples", 1)
    header = [renames.get(h.strip(), h) for h in rows[0]]
    parsed = {i: _parse_header(path, h) for i, h in enumerate(header)}
    cols = {q[0]: (i, q[1], header[i]) for i, q in parsed.items() if q}
    data = [(n + 2, r) for n, r in enumerate(rows[1:]) if any(c.strip() for c in r)]
    if len(data) < 3:
        raise DataError(path, "fewer than 3 samples", len(rows))

    if "time" in cols:
        i, unit, name = cols["time"]
        t_s = _column(path, data, i, name)
        t_ns = np.round(t_s * _QUANTITIES["time"][1][unit] * 1e9).astype(np.int64)
        tname = name
    elif "timestamp" in cols:
        i, _, tname = cols["timestamp"]
        t_ns = np.array([_iso_ns(path, line, tname, r[i]) for line, r in data], dtype=np.int64)
    else:
        raise DataError(path, "missing time column; expected 'time_s' (or another time unit) or an ISO 'Timestamp'", 1, "time_s")
    steps = np.diff(t_ns)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        k = int(bad[0]) + 1
        raise DataError(path, f"time does not increase ({t_ns[k - 1]} ns then {t_ns[k]} ns)", data[k][0], tname)

    is_dyno = "force" in cols and "displacement" in cols
    kind = kind or ("dyno" if is_dyno else "run")
    if kind == "dyno":
        need = ("force", "displacement")
        missing = [q for q in need if q not in cols]
        if missing:
            raise DataError(path, f"dyno recording lacks {missing}; expected e.g. 'Force (N)', 'Displacement (mm)'", 1, missing[0])
        keep = ("force", "displacement", "temperature")
    elif kind == "run":
        if not any(q in cols for q in _RUN_CHANNELS):
            raise DataError(path, "suspension run needs at least one of travel_m, sprung_m, unsprung_m", 1, "travel_m")
        keep = _RUN_CHANNELS
    else:
        raise ValueError(f"kind must be 'run' or 'dyno', not {kind!r}")
    channels = {}
    for q in keep:
        if q in cols:
            i, unit, name = cols[q]
            channels[q] = _to_si(q, unit, _column(path, data, i, name))
    conditions: dict[str, float | str] = conditions_from_name(path.name) if kind == "dyno" else {}
    if sidecar is not None and path.name in sidecar.files:
        conditions = sidecar.files[path.name].as_dict()
    used = {cols[q][0] for q in keep if q in cols} | {cols[k][0] for k in ("time", "timestamp") if k in cols}
    extra = _extra_columns(path, header, data, used)
    return Recording(str(path), kind, t_ns, channels, conditions, extra=extra)


def _extra_columns(path: Path, header: list[str], data, used: set[int]) -> dict[str, np.ndarray]:
    """Numeric columns the tool does not read as a known quantity, by header.

    Left out: empty headers, columns with any non-number (a note in one cell, say), and a
    known quantity's raw transducer voltage (`Force (V)` beside `Force (N)`), which is the
    measurement itself, not another channel.
    """
    out = {}
    for i, name in enumerate(header):
        if i in used or not name.strip():
            continue
        base, unit = _name_unit(name) or ("", "")
        if base in _QUANTITIES and unit == "v" and base != "velocity":
            continue
        try:
            values = np.array([float(r[i]) for _, r in data])
        except (IndexError, ValueError):
            continue
        if not np.all(np.isfinite(values)):
            continue
        factor = _UNIT_FACTORS.get(unit, 1.0) if base not in _QUANTITIES else 1.0
        if base in _QUANTITIES and unit in _QUANTITIES[base][1] and base != "temperature":
            factor = _QUANTITIES[base][1][unit]
        out[name.strip()] = values * factor
    return out


_UNIT_FACTORS = {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "n": 1.0, "kn": 1e3}
"""SI factors of a free column's unit suffix (`road_mm`, `fc_kN`); other units are kept as they are."""


def _column(path: Path, data: list[tuple[int, list[str]]], i: int, name: str) -> np.ndarray:
    out = np.empty(len(data))
    for k, (line, r) in enumerate(data):
        try:
            out[k] = float(r[i])
        except (IndexError, ValueError):
            got = r[i] if i < len(r) else "nothing"
            raise DataError(path, f"expected a number, got {got!r}", line, name) from None
        if not math.isfinite(out[k]):
            raise DataError(path, f"value is not finite ({r[i]!r})", line, name)
    return out


def trim_steady(rec: Recording, fraction: float = 0.9) -> Recording:
    """Cut a dyno recording to its steady cycles: drop the run-up before and the stop after.

    The steady part is where the stroke's speed amplitude (a moving maximum of |v|
    over one cycle) is at least `fraction` of its median over the recording; the
    longest such stretch is kept, cut to whole cycles at the upward velocity crossings
    of `cycle_starts` (a Schmitt trigger).
    """
    t, x = rec.t, rec.channels["displacement"]
    v = filtered_derivative(t, x, cutoff_hz=20.0)
    period = _dominant_period(t, v)
    n_win = max(3, round(period * rec.rate_hz))
    env = _moving_max(np.abs(v), n_win)
    level = np.median(env[env > 0.2 * env.max()])
    ok = env >= fraction * level
    # longest run of steady samples
    edges = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(np.int8), [0]])))
    starts, stops = edges[::2], edges[1::2]
    if starts.size == 0:
        raise DataError(rec.path, "no steady cycles found (the stroke never reaches a constant speed)")
    k = int(np.argmax(stops - starts))
    i0, i1 = int(starts[k]), int(stops[k])
    # the moving max spreads each edge by half a window: move inward, then to whole cycles
    i0, i1 = i0 + n_win // 2, i1 - n_win // 2
    up = cycle_starts(v)
    inside = up[(up >= i0) & (up < i1)]
    if inside.size < 2:
        raise DataError(rec.path, "fewer than one whole steady cycle after trimming run-up and stop")
    return rec.slice(int(inside[0]), int(inside[-1]) + 1)


def cycle_starts(v: np.ndarray, level: float = 0.3) -> np.ndarray:
    """Sample indices where v rises through +level·max|v| after last being below −level·max|v|.

    A Schmitt trigger: noise around a slow reversal cannot start extra cycles.
    """
    hi = level * float(np.max(np.abs(v)))
    out, armed = [], False
    for i in np.flatnonzero((v < -hi) | (v > hi)):
        if v[i] < 0:
            armed = True
        elif armed:
            out.append(i)
            armed = False
    return np.asarray(out, dtype=int)


def _dominant_period(t: np.ndarray, v: np.ndarray) -> float:
    dt = float(np.median(np.diff(t)))
    spec = np.abs(np.fft.rfft(v - v.mean()))
    freqs = np.fft.rfftfreq(v.size, dt)
    spec[0] = 0.0
    return 1.0 / float(freqs[int(np.argmax(spec))])


def _moving_max(a: np.ndarray, n: int) -> np.ndarray:
    return maximum_filter1d(a, size=n, mode="nearest")
