"""Durability outputs of a life result, as a durability engineer reads them.

Cycle counting stays ASTM E1049-85 rainflow on the compressed histories
(`life.fatigue`, the `rainflow` library); everything done with the cycles is
fatpack's (numpy-only, the building blocks GlyphWorks-style tools have): the
rainflow matrices (`find_rainflow_matrix`, range–mean and from–to on bins fixed by
the durability file, so matrices of steps and of sweep configurations add up),
the mean-stress correction (`find_goodman_equivalent_stress`, ...), and the
bilinear S–N curve with its knee (`BiLinearEnduranceCurve`: slope m1 above the
knee, m2 below).

A durability file (``--durability FILE.yaml``) names, per channel, the stress per
unit of the load, the S–N curve, the mean-stress method, the gate, the scatter
factor and the bins:

```yaml
reference_cycles: 1.0e6            # damage-equivalent loads at this count
channels:
  damper_force_N:
    stress_per_unit: 0.05          # MPa per N at the critical spot (1: the load itself)
    sn: {Sc: 90, Nc: 2.0e6, m1: 5, Nd: 1.0e7, m2: 9}
    mean_stress: {method: goodman, ultimate: 500}
    gate: 20                       # in the channel's unit: cycles smaller than this are left out
    scatter: 2.0                   # life divided by this
    bins: {lo: -4000, hi: 4000, width: 100}
```

Per channel, per step and for the whole test: damage (Miner, with the correction),
the damage-equivalent load range at `reference_cycles` (slope m1), the life in
repeats of the program (1 / (scatter · D) of the whole test), level crossings
(upward crossings of each bin edge, from the cycles: a cycle crosses every level
between its ends once upward, a half cycle half), and the matrices.

The gate drops cycles whose range is below it. For rainflow that is what a
hysteresis (racetrack) filter of the same width does to the signal before
counting: the cycles it leaves are the large ones, unchanged
(tests/life/test_life_durability.py checks it against fatpack's racetrack filter).
"""
from __future__ import annotations

import csv
from pathlib import Path
from typing import Literal

import fatpack
import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from life.fatigue import LoadHistory, cycles_from_to
from life.tally import CHANNELS, Tally
from plc.errors import ConfigError
from plc.yamlfile import YamlDoc


class DurabilityFileError(ConfigError):
    field_format = " {}:"


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SN(_Model):
    """Bilinear S–N: N = Nc·(Sc/S)^m1 above the knee (S ≥ Sd, at Nd cycles), N = Nd·(Sd/S)^m2 below."""

    Sc: float = Field(gt=0)
    """Stress range [stress unit] at `Nc` cycles (the detail category)."""
    Nc: float = Field(default=2.0e6, gt=0)
    m1: float = Field(default=5.0, gt=0)
    Nd: float = Field(default=1.0e7, gt=0)
    """Cycles at the knee."""
    m2: float = Field(default=9.0, gt=0)

    def curve(self) -> fatpack.BiLinearEnduranceCurve:
        c = fatpack.BiLinearEnduranceCurve(self.Sc)
        c.Nc, c.m1, c.Nd, c.m2 = self.Nc, self.m1, self.Nd, self.m2
        return c


class MeanStress(_Model):
    method: Literal["none", "goodman", "morrow", "walker", "swt"] = "none"
    ultimate: float | None = Field(default=None, gt=0)
    """Ultimate strength [stress unit] (goodman, morrow)."""
    gamma: float = Field(default=0.5, ge=0, le=1)
    """Walker's exponent."""

    @model_validator(mode="after")
    def _needs(self) -> "MeanStress":
        if self.method in ("goodman", "morrow") and self.ultimate is None:
            raise ValueError(f"method {self.method}: needs ultimate (the ultimate strength)")
        return self


class Bins(_Model):
    lo: float
    hi: float
    width: float = Field(gt=0)

    @model_validator(mode="after")
    def _whole(self) -> "Bins":
        n = (self.hi - self.lo) / self.width
        if n < 1 or abs(n - round(n)) > 1e-6 * max(1.0, n):
            raise ValueError(f"[{self.lo}, {self.hi}] is {n:.4g} bins of {self.width}, expected a whole number >= 1")
        return self

    def edges(self) -> np.ndarray:
        return self.lo + self.width * np.arange(int(round((self.hi - self.lo) / self.width)) + 1)


class Channel(_Model):
    stress_per_unit: float = Field(default=1.0, gt=0)
    sn: SN
    mean_stress: MeanStress = Field(default_factory=MeanStress)
    gate: float = Field(default=0.0, ge=0)
    scatter: float = Field(default=1.0, ge=1)
    bins: Bins


class DurabilityFile(_Model):
    reference_cycles: float = Field(default=1.0e6, gt=0)
    channels: dict[str, Channel]

    @model_validator(mode="after")
    def _known(self) -> "DurabilityFile":
        unknown = sorted(set(self.channels) - set(CHANNELS))
        if unknown:
            raise ValueError(f"channels: unknown {unknown}; expected some of {list(CHANNELS)}")
        return self


def load_durability(path: str | Path) -> DurabilityFile:
    doc = YamlDoc.load(path, DurabilityFileError)
    return doc.validate(DurabilityFile, doc.data)


def parse_durability(text: str, source: str = "<durability>") -> DurabilityFile:
    doc = YamlDoc(text, source, DurabilityFileError)
    return doc.validate(DurabilityFile, doc.data)


def corrected_ranges(ranges: np.ndarray, means: np.ndarray, ms: MeanStress) -> np.ndarray:
    """Equivalent zero-mean stress ranges by the chosen mean-stress correction (fatpack)."""
    if ms.method == "none" or ranges.size == 0:
        return ranges
    if ms.method == "goodman":
        return fatpack.find_goodman_equivalent_stress(ranges, means, ms.ultimate)
    if ms.method == "morrow":
        return fatpack.find_morrow_equivalent_stress(ranges, means, ms.ultimate)
    if ms.method == "walker":
        return fatpack.find_walker_equivalent_stress(ranges, means, ms.gamma)
    return fatpack.find_swt_equivalent_stress(ranges, means)


def channel_figures(history: LoadHistory, ch: Channel, reference_cycles: float, matrices: bool = True) -> dict:
    """Damage, damage-equivalent load, cycles, level crossings and (optionally) matrices of one channel."""
    frm, to, count = cycles_from_to(history)
    rng, mean = np.abs(to - frm), 0.5 * (frm + to)
    keep = rng >= max(ch.gate, np.finfo(float).tiny)
    gated = float(count[~keep].sum())
    frm, to, count, rng, mean = frm[keep], to[keep], count[keep], rng[keep], mean[keep]
    s_eq = corrected_ranges(rng * ch.stress_per_unit, mean * ch.stress_per_unit, ch.mean_stress)
    damage = float(np.sum(count / ch.sn.curve().get_endurance(s_eq))) if s_eq.size else 0.0
    m = ch.sn.m1
    # the constant range (in the channel's unit, mean-corrected) doing the same damage in reference_cycles
    del_range = float((np.sum(count * s_eq ** m) / reference_cycles) ** (1.0 / m)) / ch.stress_per_unit
    edges = ch.bins.edges()
    lo_i = np.searchsorted(edges, np.minimum(frm, to), side="right")
    hi_i = np.searchsorted(edges, np.maximum(frm, to), side="right")
    # a cycle from a to b crosses each level L with a < L <= b once upward (a half cycle: half)
    up = np.zeros(edges.size + 1)
    np.add.at(up, lo_i, count)
    np.add.at(up, hi_i, -count)
    crossings = np.cumsum(up)[:edges.size]
    out = {"damage": damage, "damage_equivalent_range": del_range, "reference_cycles": reference_cycles,
           "cycles": float(count.sum()), "gated_cycles": gated,
           "max_range": float(rng.max()) if rng.size else 0.0,
           "level_crossings": {"levels": edges.tolist(), "upward": crossings.tolist()}}
    if matrices:
        out |= range_mean_from_to(frm, to, count, ch.bins)
    return out


def range_mean_from_to(frm: np.ndarray, to: np.ndarray, count: np.ndarray, bins: Bins) -> dict:
    """The range–mean and from–to rainflow matrices on the channel's fixed bins (fatpack)."""
    edges = bins.edges()
    range_edges = bins.width * np.arange(edges.size)
    rng, mean = np.abs(to - frm), 0.5 * (frm + to)
    if count.size:
        rm = fatpack.find_rainflow_matrix(np.column_stack((rng, mean)), range_edges, edges, counts=count)
        ft = fatpack.find_rainflow_matrix(np.column_stack((frm, to)), edges, edges, counts=count)
    else:
        rm = np.zeros((range_edges.size - 1, edges.size - 1))
        ft = np.zeros((edges.size - 1, edges.size - 1))
    in_rm = (rng <= range_edges[-1]) & (mean >= edges[0]) & (mean <= edges[-1])
    in_ft = (np.minimum(frm, to) >= edges[0]) & (np.maximum(frm, to) <= edges[-1])
    return {"range_mean": {"range_edges": range_edges.tolist(), "mean_edges": edges.tolist(), "cycles": rm.tolist(),
                           "outside_cycles": float(count[~in_rm].sum())},
            "from_to": {"edges": edges.tolist(), "cycles": ft.tolist(), "outside_cycles": float(count[~in_ft].sum())}}


def durability_report(total: Tally, steps: list[Tally], dfile: DurabilityFile) -> dict:
    """Per channel of the file: the whole test (one history) and each step (its own history)."""
    out = {}
    for name, ch in dfile.channels.items():
        whole = channel_figures(total.histories[name], ch, dfile.reference_cycles)
        per_step = [channel_figures(t.histories[name], ch, dfile.reference_cycles, matrices=False) for t in steps]
        for f in per_step:
            f.pop("level_crossings")
        whole["life_repeats"] = 1.0 / (ch.scatter * whole["damage"]) if whole["damage"] > 0 else None
        whole["scatter"] = ch.scatter
        out[name] = {"total": whole, "steps": per_step}
    return out


def export(total: Tally, steps: list[tuple[str, Tally]], dfile: DurabilityFile, folder: Path) -> list[Path]:
    """cycles.csv (and cycles.parquet with pyarrow) and matrices.csv, per channel and step, on the file's bins."""
    folder.mkdir(parents=True, exist_ok=True)
    rows, mats = [], []
    for name, ch in dfile.channels.items():
        for label, tally in [("total", total), *steps]:
            frm, to, count = cycles_from_to(tally.histories[name])
            for f, t, c in zip(frm.tolist(), to.tolist(), count.tolist()):
                if abs(t - f) >= ch.gate and t != f:
                    rows.append({"channel": name, "part": label, "from": f, "to": t, "range": abs(t - f),
                                 "mean": 0.5 * (f + t), "count": c})
            keep = (np.abs(to - frm) >= ch.gate) & (to != frm)
            m = range_mean_from_to(frm[keep], to[keep], count[keep], ch.bins)
            for kind, re_, ce, cyc in (("range_mean", m["range_mean"]["range_edges"], m["range_mean"]["mean_edges"],
                                        m["range_mean"]["cycles"]),
                                       ("from_to", m["from_to"]["edges"], m["from_to"]["edges"], m["from_to"]["cycles"])):
                for i, row in enumerate(cyc):
                    for j, c in enumerate(row):
                        if c:
                            mats.append({"channel": name, "part": label, "matrix": kind, "row_lo": re_[i],
                                         "row_hi": re_[i + 1], "col_lo": ce[j], "col_hi": ce[j + 1], "cycles": c})
    paths = [_csv(folder / "cycles.csv", rows, ["channel", "part", "from", "to", "range", "mean", "count"]),
             _csv(folder / "matrices.csv", mats,
                  ["channel", "part", "matrix", "row_lo", "row_hi", "col_lo", "col_hi", "cycles"])]
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:  # Parquet is optional (the sweep extra); the CSV has the same rows
        return paths
    for stem, data in (("cycles", rows), ("matrices", mats)):
        pq.write_table(pa.Table.from_pylist(data), folder / f"{stem}.parquet")
        paths.append(folder / f"{stem}.parquet")
    return paths


def export_histories(steps: list[tuple[str, float, int, np.ndarray, float]], folder: Path) -> list[Path]:
    """Each step's last simulated period as a CSV time history with a header (time_s and CHANNELS),
    and histories.csv: which file is which step, and how many times in a row the period stands."""
    folder.mkdir(parents=True, exist_ok=True)
    index, paths = [], []
    for label, speed, repeats, rows, dt in steps:
        if rows.size == 0:
            continue
        path = folder / f"history_{label}.csv"
        table = np.column_stack((dt * np.arange(rows.shape[0]), rows))
        np.savetxt(path, table, delimiter=",", header=",".join(["time_s", *CHANNELS]), comments="", fmt="%.9g")
        index.append({"file": path.name, "part": label, "speed_kmh": speed, "repeats": repeats,
                      "samples": rows.shape[0], "dt_s": dt})
        paths.append(path)
    paths.insert(0, _csv(folder / "histories.csv", index, ["file", "part", "speed_kmh", "repeats", "samples", "dt_s"]))
    return paths


def _csv(path: Path, rows: list[dict], fields: list[str]) -> Path:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    return path
