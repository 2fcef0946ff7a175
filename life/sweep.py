"""`camdrum sweep SWEEP.yaml`: `life` over many configurations, on Dask distributed.

A sweep file names a base run file, the test programs and the parameters to vary
(any dotted path of the run file, or of the life settings behind ``life.``), and
how to sample them: a full grid, random, or a Latin hypercube (scipy.stats.qmc).
Each configuration × program is one task. The embedded default is a
`LocalCluster` of worker processes on this machine; ``--scheduler tcp://HOST:8786``
sends the same tasks to a cluster started elsewhere with ``dask scheduler`` and
``dask worker tcp://HOST:8786``.

```yaml
name: damper and spring
run: ../drive_sim/plant/examples/quarter_car.yaml   # relative to this file
programs: [front_fork, cyclic_multispeed]
settings: null                  # optional life settings file
sampling: {method: lhs, n: 40, seed: 1}             # grid | random | lhs
parameters:
  rig.damper.c_compression_Ns_per_m: {low: 600, high: 1500}
  rig.spring.k_N_per_m: {low: 20000, high: 40000, log: true}
  life.cooling.limit_c: {values: [35, 45]}
out: damper_sweep.parquet
```

Results: one Parquet row per configuration (its inputs and summary outputs),
keyed by a hash of everything the result depends on (the resolved run, program
and settings). Each finished row is written at once as its own file in
``OUT.parts/`` (atomically), and the parts are gathered into OUT at the end, so a
restarted sweep skips whatever is done, and a lost worker's task, rerun by the
scheduler, still gives one row. Results are deterministic: the same
configuration gives the same row on any worker.
"""
from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import logging
import math
import os
import sys
import time
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pydantic
from pydantic import BaseModel, ConfigDict, Field, model_validator

from plc.errors import ConfigError
from plc.yamlfile import YamlDoc

SCHEMA_VERSION = 1
"""Part of every configuration's hash: bump it when the outputs' meaning changes."""


class SweepFileError(ConfigError):
    field_format = " {}:"


class Parameter(BaseModel):
    """One swept parameter: listed `values`, or a range [low, high] (`n` points on a grid)."""

    model_config = ConfigDict(extra="forbid")

    values: list[Any] | None = Field(default=None, min_length=1)
    low: float | None = None
    high: float | None = None
    n: int | None = Field(default=None, ge=1, le=10_000)
    log: bool = False

    @model_validator(mode="after")
    def _one_kind(self) -> "Parameter":
        if self.values is None and (self.low is None or self.high is None):
            raise ValueError("give either values: [...] or low: and high:")
        if self.values is not None and (self.low is not None or self.high is not None):
            raise ValueError("give values or low/high, not both")
        if self.low is not None and self.high is not None:
            if self.high < self.low:
                raise ValueError("high must not be below low")
            if self.log and self.low <= 0:
                raise ValueError("log: true needs low > 0")
        return self


class Sampling(BaseModel):
    model_config = ConfigDict(extra="forbid")

    method: Literal["grid", "random", "lhs"] = "grid"
    n: int | None = Field(default=None, ge=1, le=1_000_000)
    """Samples for random and lhs."""
    seed: int = 0

    @model_validator(mode="after")
    def _n(self) -> "Sampling":
        if self.method != "grid" and self.n is None:
            raise ValueError(f"method {self.method}: needs n (the number of samples)")
        return self


class SweepSpec(BaseModel):
    model_config = ConfigDict(extra="forbid")

    name: str = "sweep"
    run: str
    programs: list[str] = Field(default_factory=list)
    settings: str | None = None
    evaluate: Literal["life", "simulate"] = "life"
    """life: the whole program with the steady-state shortcut; simulate: a plain run of `duration_s`."""
    duration_s: float = Field(default=2.0, gt=0)
    sampling: Sampling = Field(default_factory=Sampling)
    parameters: dict[str, Parameter] = Field(default_factory=dict)
    out: str | None = None
    """The Parquet file, relative to the sweep file; None: camdrum-out/<sweep file's name>.parquet."""

    @model_validator(mode="after")
    def _check(self) -> "SweepSpec":
        if self.evaluate == "life" and not self.programs:
            raise ValueError("programs: evaluate: life needs at least one program")
        for path, par in self.parameters.items():
            if self.sampling.method == "grid" and par.values is None and par.n is None:
                raise ValueError(f"parameters.{path}: a grid needs values: or n: points between low and high")
        return self


# --- configurations ------------------------------------------------------------------

def _scale(u: np.ndarray, par: Parameter) -> list[Any]:
    """Unit-interval samples to the parameter's values."""
    if par.values is not None:
        idx = np.minimum((u * len(par.values)).astype(int), len(par.values) - 1)
        return [par.values[i] for i in idx]
    if par.log:
        return np.exp(math.log(par.low) + u * (math.log(par.high) - math.log(par.low))).tolist()
    return (par.low + u * (par.high - par.low)).tolist()


def sample(spec: SweepSpec) -> list[dict[str, Any]]:
    """The parameter values of every configuration, in a fixed order (seeded)."""
    names = list(spec.parameters)
    if not names:
        return [{}]
    s = spec.sampling
    if s.method == "grid":
        axes = []
        for name in names:
            par = spec.parameters[name]
            if par.values is not None:
                axes.append(list(par.values))
            elif par.log:
                axes.append(np.geomspace(par.low, par.high, par.n).tolist())
            else:
                axes.append(np.linspace(par.low, par.high, par.n).tolist())
        return [dict(zip(names, combo)) for combo in itertools.product(*axes)]
    if s.method == "random":
        u = np.random.default_rng(s.seed).random((s.n, len(names)))
    else:
        from scipy.stats import qmc

        u = qmc.LatinHypercube(d=len(names), seed=s.seed).random(s.n)
    cols = [_scale(u[:, j], spec.parameters[name]) for j, name in enumerate(names)]
    return [dict(zip(names, row)) for row in zip(*cols)]


def config_hash(payload: dict) -> str:
    text = json.dumps({k: payload[k] for k in ("run", "program", "settings", "evaluate", "duration_s")} |
                      {"schema": SCHEMA_VERSION}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def payloads(spec: SweepSpec, base: Path, source: str = "<sweep>") -> list[dict]:
    """Every task, validated here (before any worker starts): resolved run, program and settings."""
    from drive_sim.plant.config import load_run
    from life.mechanics import unsupported
    from life.settings import load_settings
    from networks.program_file import load_program

    def where(p: str) -> Path:
        path = Path(p)
        return path if path.is_absolute() else base / path

    run = load_run(where(spec.run))
    settings = load_settings(where(spec.settings) if spec.settings else None)
    programs = []
    for name in spec.programs or [None]:
        if name is None:
            programs.append((None, None))
            continue
        local = where(name)
        prog = load_program(local if local.suffix in (".yaml", ".yml") and local.exists() else name)
        programs.append((name, prog.model_dump(mode="json")))
    for path in spec.parameters:
        try:
            if path.startswith("life."):
                settings.with_values({path[5:]: settings_value(settings, path[5:])})
            elif not path.startswith("effects."):  # an effect named here is created (RunConfig.with_values)
                run.get_value(path)
        except (KeyError, IndexError, AttributeError, TypeError, ValueError):
            raise SweepFileError("names no parameter of the run file (or of the life settings after life.)",
                                 source, field=f"parameters.{path}") from None
    out = []
    for i, values in enumerate(sample(spec)):
        run_values = {k: v for k, v in values.items() if not k.startswith("life.")}
        life_values = {k[5:]: v for k, v in values.items() if k.startswith("life.")}
        try:
            run_i = run.with_values(run_values) if run_values else run
            settings_i = settings.with_values(life_values) if life_values else settings
        except pydantic.ValidationError as exc:
            raise SweepFileError(f"configuration {i} {values}: {_explain(exc, values)}", source) from None
        if spec.evaluate == "life" and (why := unsupported(run_i)) is not None:
            # refused here, not on a worker: the engine could not honour it, and no work is sent
            field, reason = why
            swept = [p for p in values if p == field or p.startswith(field + ".")]
            raise SweepFileError(f"configuration {i} {values}: {field} {reason}" if not swept else
                                 f"{reason} (configuration {i} {values})", source,
                                 field=f"parameters.{swept[0]}" if swept else None)
        for name, prog in programs:
            p = {"index": len(out), "values": values, "program_name": name, "program": prog,
                 "run": run_i.model_dump(mode="json"), "settings": settings_i.model_dump(mode="json"),
                 "evaluate": spec.evaluate, "duration_s": spec.duration_s}
            p["hash"] = config_hash(p)
            out.append(p)
    return out


def settings_value(settings, path: str) -> Any:
    node: Any = settings
    for part in path.split("."):
        node = node[int(part)] if isinstance(node, tuple) else getattr(node, part)
    return node


def _explain(exc: pydantic.ValidationError, values: dict) -> str:
    """The refusal that concerns a swept parameter, in one line."""
    for path in values:
        parts = (path[5:] if path.startswith("life.") else path).split(".")
        for e in exc.errors():
            if [str(p) for p in e["loc"] if str(p) in parts] == parts:
                return f"{path}: {e['msg'].removeprefix('Value error, ')} (got {e.get('input')!r})"
    e = exc.errors()[0]
    return f"{'.'.join(map(str, e['loc']))}: {e['msg']}"


# --- one task (runs on a worker) -------------------------------------------------------

def evaluate(payload: dict) -> dict:
    """One configuration's row: its inputs and summary outputs (deterministic).

    A configuration the engine refuses raises (`LifeError`): it is a failure, never a row.
    """
    from drive_sim.plant.config import RunConfig
    from life.settings import LifeSettings

    row: dict[str, Any] = {"config_hash": payload["hash"], "config_index": payload["index"],
                           "program": payload["program_name"] or ""}
    row.update({f"in:{k}": v for k, v in payload["values"].items()})
    run = RunConfig.model_validate(payload["run"])
    if payload["evaluate"] == "simulate":
        from drive_sim.plant.simulate import simulate

        summary = simulate(run, payload["duration_s"]).summary.as_dict()
        row.update({f"out:{k}": v for k, v in summary.items()})
        return row
    from life.report import life_report
    from life.steady import run_life
    from networks.program_file import TestProgram

    result = run_life(run, TestProgram.model_validate(payload["program"]),
                      LifeSettings.model_validate(payload["settings"]))
    rep = life_report(result)
    t, th = rep["total"], rep["thermal"]
    trip = th["interlock_trip"]
    row.update({
        "out:rotations": rep["rotations"], "out:test_duration_s": rep["test_duration_s"],
        "out:damage_spring": t["damage_spring"], "out:damage_damper": t["damage_damper"],
        "out:peak_compression_m": t["peak_compression_m"], "out:peak_rebound_m": t["peak_rebound_m"],
        "out:peak_travel_velocity_m_per_s": t["peak_travel_velocity_m_per_s"],
        "out:peak_damper_force_N": t["peak_damper_force_N"], "out:peak_tire_force_N": t["peak_tire_force_N"],
        "out:bottoming_events": t["bottoming_events"], "out:lift_offs": t["lift_offs"],
        "out:energy_damper_J": t["energy_damper_J"],
        "out:max_oil_c": th["max_c"][0], "out:max_body_c": th["max_c"][1], "out:max_motor_c": th["max_c"][3],
        "out:final_oil_c": th["final_c"][0], "out:cooling_duty": th["cooling_duty"],
        "out:trip_s": trip["t_s"] if trip else None,
        "out:trip_thermometer": trip["thermometer"] if trip else 0,
        "out:stationary_steps": sum(s["steady"] == "stationary" for s in rep["steps"]),
        "out:simulated_revolutions": rep["simulated_revolutions"],
    })
    return row


# --- results on disk -------------------------------------------------------------------

def parts_dir(out: Path) -> Path:
    return out.with_name(out.name + ".parts")


def _write_row(row: dict, folder: Path) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    folder.mkdir(parents=True, exist_ok=True)
    final = folder / f"{row['config_hash']}.parquet"
    tmp = folder / f".{row['config_hash']}.{os.getpid()}.tmp"
    pq.write_table(pa.Table.from_pylist([row]), tmp)
    os.replace(tmp, final)  # atomic: a part is whole or absent


def done_hashes(out: Path) -> set[str]:
    import pyarrow.parquet as pq

    done = set()
    if out.exists():
        table = pq.read_table(out)
        # a row holding an error (written by earlier versions) is no result: its task is retried
        done |= {r["config_hash"] for r in table.to_pylist() if not r.get("error")}
    folder = parts_dir(out)
    if folder.is_dir():
        done |= {p.stem for p in folder.glob("*.parquet")}
    return done


def gather(out: Path) -> int:
    """Fold the parts into OUT (one row per hash, ordered by configuration index); returns the rows."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    tables = []
    if out.exists():
        tables.append(pq.read_table(out))
    folder = parts_dir(out)
    parts = sorted(folder.glob("*.parquet")) if folder.is_dir() else []
    tables += [pq.read_table(p) for p in parts]
    if not tables:
        return 0
    table = pa.concat_tables(tables, promote_options="default")
    rows = {}
    for r in table.to_pylist():
        if not r.get("error"):  # earlier versions wrote failures as rows: they are dropped, to be retried
            rows.setdefault(r["config_hash"], r)
    ordered = sorted(rows.values(), key=lambda r: (r["config_index"], r["config_hash"]))
    tmp = out.with_name(f".{out.name}.tmp")
    pq.write_table(pa.Table.from_pylist(ordered), tmp)
    os.replace(tmp, out)
    for p in parts:
        p.unlink()
    if folder.is_dir() and not any(folder.iterdir()):
        folder.rmdir()
    return len(ordered)


# --- the sweep -------------------------------------------------------------------------

def run_sweep(tasks: list[dict], client, out: Path, progress: bool = True) -> dict:
    """Evaluate the tasks not yet done on the Dask `client`, writing each row as it arrives."""
    from dask.distributed import as_completed
    from tqdm import tqdm

    done = done_hashes(out)
    todo = [t for t in tasks if t["hash"] not in done]
    unique = list({t["hash"]: t for t in todo}.values())
    bar = tqdm(total=len(unique), desc="sweep", unit="config", file=sys.stderr, disable=not progress)
    futures = {client.submit(evaluate, t, key=f"camdrum-life-{t['hash']}", pure=False): t for t in unique}
    failed, computed, interrupted = [], 0, False
    t0 = time.perf_counter()
    try:
        for fut in as_completed(futures):
            try:
                row = fut.result()
            except Exception as exc:  # a task that raised: a failure, reported; no row, so a resume retries it
                t = futures[fut]
                failed.append({"config_index": t["index"], "config_hash": t["hash"],
                               "program": t["program_name"] or "", "values": t["values"],
                               "error": f"{type(exc).__name__}: {exc}"})
            else:
                _write_row(row, parts_dir(out))
                computed += 1
            bar.update(1)
    except KeyboardInterrupt:  # Ctrl-C: keep every row that arrived, so the same command resumes
        interrupted = True
    finally:
        bar.close()
    wall = time.perf_counter() - t0
    rows = gather(out)
    failed.sort(key=lambda f: f["config_index"])
    return {"configs": len(tasks), "already_done": len(tasks) - len(todo), "computed": computed,
            "failed": failed, "rows": rows, "wall_s": wall, "interrupted": interrupted}


def load_spec(path: str | Path) -> SweepSpec:
    doc = YamlDoc.load(path, SweepFileError)
    return doc.validate(SweepSpec, doc.data)


def _check_out(out: Path) -> str | None:
    """Why the results could not be written (found before any worker starts), or None."""
    folder = parts_dir(out)
    created = not folder.exists()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".probe.{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
        if created:
            folder.rmdir()
    except OSError as exc:
        return f"{out}: cannot write the results there ({exc.strerror or exc})"
    if out.is_dir():
        return f"{out}: is a folder; out: names the Parquet file"
    return None


def local_cluster(workers: int):
    """A LocalCluster of `workers` single-threaded processes, without a dashboard.

    Its scheduler still serves HTTP, on 8787 by default; when another cluster holds
    that port, dask warns in four lines and takes another. Nothing here uses the port.
    """
    import warnings

    from dask.distributed import LocalCluster

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Port 8787 is already in use", category=UserWarning)
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                            dashboard_address=None, silence_logs=logging.ERROR)


def make_client(scheduler: str | None, workers: int):
    """A client on the given scheduler, or on a LocalCluster of `workers` single-threaded processes."""
    from dask.distributed import Client

    if scheduler:
        return Client(scheduler, timeout="20s"), None
    cluster = local_cluster(workers)
    return Client(cluster), cluster


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="camdrum sweep", description=__doc__.split("\n\n")[0])
    p.add_argument("sweep", type=Path, help="sweep file (YAML)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:8786", help="use this Dask cluster, unchanged")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="local worker processes (default: cores)")
    p.add_argument("--out", type=Path, default=None, help="Parquet file (default: the sweep file's out:, or camdrum-out/SWEEP.parquet)")
    p.add_argument("--dry-run", action="store_true", help="list the configurations and stop")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.add_argument("--keep-going", action="store_true",
                   help="exit 0 even when configurations failed (they are still reported, and retried on resume)")
    args = p.parse_args(argv)
    if args.workers < 1:
        print("camdrum sweep: --workers must be at least 1", file=sys.stderr)
        return 2
    try:
        spec = load_spec(args.sweep)
        tasks = payloads(spec, args.sweep.parent, str(args.sweep))
    except ConfigError as exc:
        print(f"camdrum sweep: {exc}", file=sys.stderr)
        return 2
    out = args.out or (args.sweep.parent / spec.out if spec.out
                       else Path("camdrum-out") / f"{args.sweep.stem}.parquet")
    if (problem := _check_out(out)) is not None:
        print(f"camdrum sweep: {problem}", file=sys.stderr)
        return 2
    if args.dry_run:
        done = done_hashes(out)
        for t in tasks:
            print(f"{t['index']:>5} {t['hash']} {'done' if t['hash'] in done else 'todo'} "
                  f"{t['program_name'] or '-'} {json.dumps(t['values'])}")
        return 0
    try:
        client, cluster = make_client(args.scheduler, args.workers)
    except OSError as exc:
        print(f"camdrum sweep: cannot reach the scheduler {args.scheduler}: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:  # dask's own parse of the address
        print(f"camdrum sweep: --scheduler {args.scheduler}: not a scheduler address, expected tcp://HOST:PORT "
              f"({exc})", file=sys.stderr)
        return 2
    try:
        stats = run_sweep(tasks, client, out, progress=not args.quiet)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    print(f"{spec.name}: {stats['configs']} configurations, {stats['already_done']} already done, "
          f"{stats['computed']} computed, {len(stats['failed'])} failed in {stats['wall_s']:.1f} s; "
          f"{stats['rows']} rows in {out}")
    for f in stats["failed"]:
        print(f"failed: configuration {f['config_index']} {f['config_hash']} {f['program'] or '-'} "
              f"{json.dumps(f['values'])}: {f['error']}", file=sys.stderr)
    if stats["interrupted"]:
        print(f"camdrum sweep: interrupted; the rows done are kept in {out}: the same command goes on "
              "from there", file=sys.stderr)
        return 130
    if stats["failed"]:
        print(f"camdrum sweep: {len(stats['failed'])} configurations failed; they have no row and the same "
              "command retries them" + ("" if args.keep_going else " (give --keep-going to exit 0 all the same)"),
              file=sys.stderr)
        return 0 if args.keep_going else 1
    return 0
