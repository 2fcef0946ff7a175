"""`camdrum bench discovery [--json]`: the hidden-effect suite and the independent suite.

The kernel suite: each case is a synthetic recording (`synthetic.make_case`) with one
hidden effect of the library (two random cases per id), a null case or an out-of-library
cause. A case is correct when the verdict matches and, for an `explained` case, the
best finding names the hidden effect (an eccentric drum: the drum-order-1 data term).

The independent suite (`truth.suite`): recordings from two separate simulators, written apart
from the plant and from each other (`truth.model`, `truth.second`), whose effects have other
forms than the candidates' (`independent_*`, with a per-class and a per-model breakdown).
Precision is the share of the library causes the top finding names that were really hidden
(`precision`, `independent_precision`); accuracy the share of cases named right. Prints cases, correct, accuracy, the median and largest time per case (wall
and CPU: on a shared machine the CPU time is the one that says what a quiet machine
would take) and the relative error of the recovered parameters; progress goes to stderr.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

from drive_sim.plant.config import RunConfig

from .discover import discover
from .effects import LIBRARY
from .problem import make_problem
from .synthetic import make_case, suite


def run_case(hidden: str, seed: int, duration_s: float, rate_hz: float | None) -> dict:
    case = make_case(hidden, seed, duration_s=duration_s, rate_hz=rate_hz)
    t0, c0 = time.perf_counter(), time.process_time()
    pb = make_problem(case.recording(), RunConfig.model_validate(case.run))
    res = discover(pb)
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    best = res.ranked[0] if res.ranked else None
    found = best.name if best is not None else None
    hidden_ids = [hidden] if hidden in LIBRARY else []
    if hidden == "drum_runout":  # the data-driven step names it: a road height once per revolution
        ok = best is not None and "data:drum_order:1" in best.effects
    else:
        ok = res.verdict == case.expected and (case.expected != "explained" or found == hidden)
    out = {"hidden": hidden, "seed": seed, "expected": case.expected, "verdict": str(res.verdict), "found": found,
           "correct": ok, "seconds": seconds, "cpu_seconds": cpu, "rate_hz": case.rate_hz,
           "speed_kmh": case.run["drum"]["speed_kmh"], **_named(best, hidden_ids), "tests": res.tests}
    if best is not None and case.primary and case.primary in best.values:
        out["truth"] = case.truth[case.primary]
        out["estimate"] = best.values[case.primary]
    return out


def _named(best, hidden_ids: list[str]) -> dict:
    """The library causes the top finding names, and how many of them were really hidden."""
    named = [e for e in (best.effects if best is not None else ()) if e in LIBRARY]
    return {"named": named, "hidden_ids": hidden_ids, "named_right": sum(e in hidden_ids for e in named)}


def precision(results: list[dict]) -> float | None:
    """Causes named that were hidden, over all causes named (None: nothing named)."""
    named = sum(len(r["named"]) for r in results)
    return sum(r["named_right"] for r in results) / named if named else None


def run_independent(spec, seed: int) -> dict:
    # the independent simulator is loaded only when its suite runs
    from .truth.suite import make_independent

    case = make_independent(spec, seed)
    t0, c0 = time.perf_counter(), time.process_time()
    res = discover(make_problem(case.recording(), RunConfig.model_validate(case.run)))
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    top = res.ranked[0].effects if res.ranked else None
    best = res.ranked[0] if res.ranked else None
    return {**_named(best, [e for e in spec.expected if e in LIBRARY]), "tests": res.tests, "model": spec.model,
            "case": spec.name, "class": "+".join(spec.expected), "rig": spec.rig, "rate_hz": spec.rate_hz,
            "revolutions": spec.revolutions, "verdict": str(res.verdict), "found": "+".join(top) if top else None,
            "correct": case.correct(res.verdict, top), "seconds": seconds, "cpu_seconds": cpu}


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="camdrum bench discovery", description=__doc__.split("\n\n")[0])
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    p.add_argument("--per-effect", type=int, default=2, help="cases per effect id (default 2)")
    p.add_argument("--duration", type=float, default=10.0, help="recording length [s] (default 10)")
    p.add_argument("--rate", type=float, default=1000.0, help="sample rate [Hz] (default 1000; 0 = random)")
    p.add_argument("--seed", type=int, default=1000, help="first case's seed (default 1000)")
    p.add_argument("--cases-out", help="write every case's outcome to this JSON file")
    p.add_argument("--independent-only", action="store_true", help="run only the independent suite")
    p.add_argument("--no-independent", action="store_true", help="skip the independent suite")
    p.add_argument("--truth", choices=("first", "second", "both"), default="both",
                   help="which truth model's cases the independent suite runs (default both)")
    p.add_argument("--shard", default="1/1", help="K/N: run every N-th independent case from the K-th (a loaded "
                                                  "machine's several processes; merge their --cases-out)")
    args = p.parse_args(argv)
    try:
        shard_k, shard_n = (int(x) for x in args.shard.split("/"))
        assert 1 <= shard_k <= shard_n
    except (ValueError, AssertionError):
        p.error("--shard must be K/N with 1 <= K <= N")
    if args.per_effect < 0 or args.duration <= 0 or args.rate < 0:
        p.error("--per-effect must be ≥ 0, --duration > 0 and --rate ≥ 0")
    cases = [] if args.independent_only else suite(n_per_effect=args.per_effect, duration_s=args.duration,
                                                   rate_hz=args.rate or None, seed0=args.seed)
    results = []
    for i, (hidden, seed, dur, rate) in enumerate(cases):
        r = run_case(hidden, seed, dur, rate)
        results.append(r)
        print(f"[{i + 1}/{len(cases)}] {hidden:<18} -> {r['verdict']:<11} {r['found'] or '':<24} "
              f"{'ok' if r['correct'] else 'WRONG'} {r['seconds']:.1f} s ({r['cpu_seconds']:.1f} s CPU)",
              file=sys.stderr, flush=True)
    correct = sum(r["correct"] for r in results)
    rel = [abs(r["estimate"] / r["truth"] - 1) for r in results if r.get("truth")]
    figures = {"cases": len(results), "correct": correct, "accuracy": correct / len(results) if results else None,
               "precision": precision(results),
               "median_seconds_per_case": statistics.median(r["seconds"] for r in results) if results else None,
               "max_seconds_per_case": max(r["seconds"] for r in results) if results else None,
               "median_cpu_seconds_per_case": statistics.median(r["cpu_seconds"] for r in results) if results else None,
               "max_cpu_seconds_per_case": max(r["cpu_seconds"] for r in results) if results else None,
               "parameter_median_rel_error": statistics.median(rel) if rel else None,
               "parameter_max_rel_error": max(rel) if rel else None,
               "recording_s": args.duration, "rate_hz": args.rate or "random"}
    independent = []
    if not args.no_independent:
        from .truth.suite import independent_suite

        specs = independent_suite(models=("first", "second") if args.truth == "both" else (args.truth,))
        specs = specs[shard_k - 1::shard_n]
        for i, (spec, seed) in enumerate(specs):
            r = run_independent(spec, seed)
            independent.append(r)
            print(f"[independent {i + 1}/{len(specs)}] {spec.name:<34} -> {r['verdict']:<11} {r['found'] or '':<36} "
                  f"{'ok' if r['correct'] else 'WRONG'} {r['seconds']:.1f} s ({r['cpu_seconds']:.1f} s CPU)",
                  file=sys.stderr, flush=True)
        ok = sum(r["correct"] for r in independent)
        per_class: dict[str, list[dict]] = {}
        for r in independent:
            per_class.setdefault(r["class"], []).append(r)
        figures.update({"independent_cases": len(independent), "independent_correct": ok,
                        "independent_accuracy": ok / len(independent),
                        "independent_precision": precision(independent),
                        "independent_per_class": {k: f"{sum(r['correct'] for r in v)}/{len(v)}"
                                                  for k, v in per_class.items()},
                        "independent_precision_per_class": {k: precision(v) for k, v in per_class.items()},
                        "independent_by_model": {
                            m: {"cases": len(rs), "accuracy": sum(r["correct"] for r in rs) / len(rs),
                                "precision": precision(rs)}
                            for m in sorted({r["model"] for r in independent})
                            for rs in [[r for r in independent if r["model"] == m]]},
                        "independent_max_seconds_per_case": max(r["seconds"] for r in independent),
                        "independent_median_seconds_per_case": statistics.median(r["seconds"] for r in independent),
                        "independent_median_cpu_seconds_per_case": statistics.median(
                            r["cpu_seconds"] for r in independent)})
    if args.cases_out:
        with open(args.cases_out, "w") as fh:
            json.dump({"kernel": results, "independent": independent}, fh, indent=2)
    from plc.bench import print_figures

    print_figures(figures, args.json)
    return 0
