"""A life result as figures: the JSON report, the printed summary, the shortcut's honesty check."""
from __future__ import annotations

import math

import numpy as np

from drive_sim.plant.config import RunConfig
from life.settings import LifeSettings
from life.steady import EnsembleResult, LifeResult, StepResult, run_life
from life.thermal import NAMES
from networks.program_file import TestProgram

CURVE_POINTS = 2000
HONESTY_GOALS = {"damage": 0.01, "peak_travel_mm": 0.1, "temperature_c": 0.5}
"""The shortcut against the full simulation: relative damage, peak travel [mm], temperature [°C]."""


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


def _step_dict(s: StepResult) -> dict:
    t = s.tally.as_dict()
    ps = s.planned
    return {"index": ps.index, "step": ps.step, "cycle": ps.cycle, "speed_kmh": ps.speed_kmh,
            "rotations": ps.rotations, "steady": s.steady, "period_revolutions": s.period,
            "simulated_revolutions": round(s.simulated_revolutions, 6),
            "repeated_revolutions": s.repeated_revolutions, "fade_resolves": s.resolves,
            "t_start_s": s.t_start_s, "t_end_s": s.t_end_s,
            **{k: _finite(v) if isinstance(v, float) else v for k, v in t.items()}}


def _thin(values: list[float], stride: int) -> list[float]:
    return [round(v, 4) for v in values[::stride]]


BAND_KEYS = ("damage_spring", "damage_damper", "peak_compression_m", "bottoming_events")
"""The figures an ensemble gives as a distribution (median and 5–95 % band)."""


def _band(values: list[float]) -> dict:
    """Median, and the 5–95 % band a further run from a nearby entry state falls in.

    The band is the Student-t prediction interval of the n runs (mean ± t₀.₉₅,ₙ₋₁·s·√(1 + 1/n)):
    the empirical 5 and 95 % points of a dozen runs are too narrow for the next one, since
    they are estimated from those same few runs. The runs' own min and max are given beside it.
    """
    from scipy.stats import t as student_t

    v = np.asarray(values, dtype=float)
    n, med = v.size, float(np.median(v))
    if n < 2:
        return {"p5": med, "median": med, "p95": med, "min": med, "max": med}
    half = float(student_t.ppf(0.95, n - 1) * v.std(ddof=1) * np.sqrt(1.0 + 1.0 / n))
    return {"p5": float(v.mean() - half), "median": med, "p95": float(v.mean() + half),
            "min": float(v.min()), "max": float(v.max())}


def _spread(values: list[float]) -> float:
    """(max − min) / |median|: how far apart the entry states put a figure."""
    v = np.asarray(values, dtype=float)
    med = abs(float(np.median(v)))
    return float(v.max() - v.min()) / med if med > 0 else float(v.max() - v.min())


def regime(ens: EnsembleResult, j: int, figures: list[dict]) -> dict:
    """Step `j`'s regime (periodic, period-k, chaotic, sensitive, transient only) and why, from the ensemble.

    `figures` are the step's `tally.as_dict()` per run, the nominal first.
    """
    e = ens.nominal.settings.ensemble
    conv = ens.nominal.settings.convergence
    runs = ens.all
    n = len(runs)
    steps = [r.steps[j] for r in runs]
    dmg = max(_spread([f[k] for f in figures]) for k in ("damage_spring", "damage_damper"))
    peak = float(np.ptp([f["peak_compression_m"] for f in figures]))
    bottoms = sorted({f["bottoming_events"] for f in figures})
    agree = dmg <= e.spread_rel and peak <= e.spread_peak_m and len(bottoms) == 1
    spread = f"damage spread {dmg * 100:.3g} %, peak spread {peak * 1000:.3g} mm over {n} entry states"
    nominal = steps[0]
    if nominal.steady in ("transient", "stop"):
        name = "transient only"
        why = ("the coast-down" if nominal.steady == "stop" else "the step ends during its ramp") + f"; {spread}"
    elif not ens.nominal.shortcut:
        name = "simulated" if agree else "sensitive"
        why = f"every revolution simulated; {spread}"
    elif any(s.steady == "stationary" for s in steps):
        lost = sum(s.steady == "stationary" for s in steps)
        name = "chaotic"
        why = f"no period within {conv.max_revolutions} revolutions for {lost} of {n} entry states; {spread}"
    elif any(s.steady != "periodic" for s in steps):
        # the step ran out before a period showed: every revolution of it was simulated
        name = "transient only"
        why = (f"the step ended after {nominal.simulated_revolutions:.0f} revolutions, before a period could be "
               f"found; {spread}")
    elif len({s.period for s in steps}) > 1:
        name = "sensitive"
        why = f"the entry states settle on different responses (periods {sorted({s.period for s in steps})}); {spread}"
    elif not agree:
        name = "sensitive"
        why = (f"all {n} entry states converge to period {nominal.period}, but their transients from the previous "
               f"step's states differ; {spread}")
    else:
        k = nominal.period
        name = "periodic" if k == 1 else f"period-{k}"
        why = f"all {n} entry states converge to period {k}; {spread}"
    distribution = not agree or name in ("chaotic", "sensitive")
    return {"regime": name, "regime_reason": why, "distribution": distribution,
            "spread": {"damage_rel": dmg, "peak_m": peak, "bottoming_events": bottoms},
            "bands": {k: _band([f[k] for f in figures]) for k in BAND_KEYS}, "entry_states": n}


def ensemble_report(ens: EnsembleResult) -> dict:
    """The nominal run's report with each step's regime and, per step and in total, the ensemble's bands."""
    rep = life_report(ens.nominal)
    for j, step in enumerate(rep["steps"]):
        figures = [step] + [r.steps[j].tally.as_dict() for r in ens.members]
        step.update(regime(ens, j, figures))
    totals = [rep["total"]] + [r.total.as_dict() for r in ens.members]
    rep["total"]["bands"] = {k: _band([t[k] for t in totals]) for k in BAND_KEYS}
    rep["total"]["distribution"] = any(s["distribution"] for s in rep["steps"])
    rep["ensemble"] = {"entry_states": len(ens.all), "wall_s": round(ens.wall_s, 3),
                       "settings": ens.nominal.settings.ensemble.model_dump(mode="json")}
    rep["wall_s"] = round(ens.wall_s, 3)
    return rep


def life_report(result: LifeResult) -> dict:
    """Everything `camdrum life --json` writes."""
    rec = result.thermal
    stride = max(1, len(rec.t_s) // CURVE_POINTS)
    duration = result.thermal.t_s[-1] if rec.t_s else 0.0
    trip = None
    if rec.trip is not None:
        step = result.step_at(rec.trip.t_s)
        trip = {"thermometer": rec.trip.thermometer, "name": NAMES[rec.trip.thermometer - 1],
                "t_s": rec.trip.t_s, "temperature_c": rec.trip.temperature_c, "reason": rec.trip.reason,
                "rotation": round(result.revolution_at(rec.trip.t_s), 1),
                "step": step.planned.step if step else None, "cycle": step.planned.cycle if step else None}
    total = result.total.as_dict()
    steps = [s for s in result.steps]
    return {
        "program": result.program.name,
        "shortcut": result.shortcut,
        "wall_s": round(result.wall_s, 3),
        "rotations": round(total["revolutions"], 3),
        "test_duration_s": duration,
        "simulated_revolutions": round(sum(s.simulated_revolutions for s in steps), 3),
        "repeated_revolutions": sum(s.repeated_revolutions for s in steps),
        "total": {k: _finite(v) if isinstance(v, float) else v for k, v in total.items()},
        "steps": [_step_dict(s) for s in steps],
        "thermal": {
            "thermometers": list(NAMES),
            "final_c": [rec.oil_c[-1], rec.body_c[-1], result.settings.thermal.ambient_c, rec.motor_c[-1]],
            "max_c": [max(rec.oil_c), max(rec.body_c), result.settings.thermal.ambient_c, max(rec.motor_c)],
            "cooling_duty": result.cooling_s / duration if duration else 0.0,
            "cooling_switches": len(rec.switch_times_s),
            "cooling_method": result.settings.cooling.method,
            "armed_s": rec.armed_s,
            "interlock_trip": trip,
            "curve": {"t_s": _thin(rec.t_s, stride), "oil_c": _thin(rec.oil_c, stride),
                      "body_c": _thin(rec.body_c, stride), "motor_c": _thin(rec.motor_c, stride),
                      "cooling": rec.cooling[::stride]},
        },
        "settings": result.settings.model_dump(mode="json"),
    }


def format_report(report: dict) -> str:
    """The printed summary: one line per step, then the totals and the heat."""
    lines = [f"program: {report['program']}: {report['rotations']:.0f} rotations, "
             f"{report['test_duration_s'] / 3600:.2f} h of test, {report['wall_s']:.2f} s wall "
             f"({report['simulated_revolutions']:.0f} revolutions simulated, "
             f"{report['repeated_revolutions']} from the steady state)", "",
             f"{'step':>4} {'pass':>4} {'km/h':>5} {'rotations':>9} {'steady':>12} {'peak mm':>8} "
             f"{'bottom':>7} {'lift':>7} {'D spring':>10} {'D damper':>10} {'energy kJ':>10}"]
    for s in report["steps"]:
        steady = s.get("regime") or s["steady"] + (f"/{s['period_revolutions']}" if s["period_revolutions"] > 1 else "")
        steady += "*" if s.get("distribution") else ""
        peak = s["peak_compression_m"]
        lines.append(f"{s['step'] or 'stop':>4} {s['cycle'] or '':>4} {s['speed_kmh']:>5g} {s['rotations']:>9} "
                     f"{steady:>12} {peak * 1000 if peak is not None else float('nan'):>8.2f} "
                     f"{s['bottoming_events']:>7} {s['lift_offs']:>7} {s['damage_spring']:>10.3g} "
                     f"{s['damage_damper']:>10.3g} {s['energy_damper_J'] / 1000:>10.1f}")
    stationary = [s for s in report["steps"] if s["steady"] == "stationary"]
    marked = [s for s in report["steps"] if s.get("distribution")]
    if "ensemble" in report:
        lines += ["", f"regimes, from {report['ensemble']['entry_states']} entry states per step "
                      "(* a distribution: the nominal figure is one sample of it):"]
        for s in report["steps"]:
            lines.append(f"  step {s['step'] or 'stop'} pass {s['cycle'] or '-'} {s['speed_kmh']:g} km/h: "
                         f"{s['regime']}: {s['regime_reason']}")
        for s in marked:
            b = s["bands"]
            lines.append(f"  * step {s['step'] or 'stop'} pass {s['cycle'] or '-'}: damage damper "
                         f"{b['damage_damper']['median']:.4g} [{b['damage_damper']['p5']:.4g}, "
                         f"{b['damage_damper']['p95']:.4g}], spring {b['damage_spring']['median']:.4g} "
                         f"[{b['damage_spring']['p5']:.4g}, {b['damage_spring']['p95']:.4g}], peak "
                         f"{b['peak_compression_m']['median'] * 1000:.2f} [{b['peak_compression_m']['p5'] * 1000:.2f}, "
                         f"{b['peak_compression_m']['p95'] * 1000:.2f}] mm, bottoming "
                         f"{b['bottoming_events']['median']:.0f} [{b['bottoming_events']['p5']:.0f}, "
                         f"{b['bottoming_events']['p95']:.0f}] (median [5 %, 95 %])")
    if stationary and "ensemble" not in report:
        sample = report["settings"]["convergence"]["sample_revolutions"]
        lines += ["", f"note: {len(stationary)} step(s) never repeat (stationary, a chaotic response): their figures "
                      f"stand on a sample of {sample} revolutions, and their peaks are the sample's; "
                      "use convergence.sample_revolutions or --full for more"]
    t = report["total"]
    lines += ["", f"total: peak travel {t['peak_compression_m'] * 1000:.2f} mm compression, "
                  f"{t['peak_rebound_m'] * 1000:.2f} mm rebound; {t['bottoming_events']} bottoming events "
                  f"(at {t['bottoming_travel_m'] * 1000:g} mm), {t['lift_offs']} lift-offs",
              f"       Miner damage spring {t['damage_spring']:.4g}, damper {t['damage_damper']:.4g} "
              f"(whole history; {t['fatigue']['damper']['cycles']:.4g} damper cycles, "
              f"largest range {t['fatigue']['damper']['max_range_N']:.0f} N)",
              f"       damper energy {t['energy_damper_J'] / 1e6:.3f} MJ"]
    if t.get("distribution"):
        b = t["bands"]
        lines.append(f"       over the entry states (median [5 %, 95 %]): damage spring {b['damage_spring']['median']:.4g} "
                     f"[{b['damage_spring']['p5']:.4g}, {b['damage_spring']['p95']:.4g}], damper "
                     f"{b['damage_damper']['median']:.4g} [{b['damage_damper']['p5']:.4g}, "
                     f"{b['damage_damper']['p95']:.4g}], peak {b['peak_compression_m']['median'] * 1000:.2f} "
                     f"[{b['peak_compression_m']['p5'] * 1000:.2f}, {b['peak_compression_m']['p95'] * 1000:.2f}] mm")
    for name, d in report.get("durability", {}).items():
        t = d["total"]
        life = f"{t['life_repeats']:.4g} repeats of the program" if t["life_repeats"] else "no damage"
        lines.append(f"durability {name}: damage {t['damage']:.4g} (S–N with knee, mean-stress corrected), "
                     f"DEL {t['damage_equivalent_range']:.4g} at {t['reference_cycles']:.3g} cycles, life {life} "
                     f"(scatter {t['scatter']:g}); {t['cycles']:.4g} cycles, {t['gated_cycles']:.4g} below the gate")
    th = report["thermal"]
    lines.append("heat: max " + ", ".join(f"{n} {v:.1f} °C" for n, v in zip(th["thermometers"], th["max_c"]))
                 + f"; cooling ({th['cooling_method']}) on {th['cooling_duty'] * 100:.1f} % of the time, "
                   f"{th['cooling_switches']} switchings")
    trip = th["interlock_trip"]
    if trip:
        lines.append(f"interlock: thermometer {trip['thermometer']} ({trip['name']}) trips {trip['reason']} at "
                     f"{trip['t_s']:.0f} s (rotation {trip['rotation']:.0f}, step {trip['step']}, pass {trip['cycle']}) "
                     f"at {trip['temperature_c']:.1f} °C; the figures above assume the test runs on")
    else:
        lines.append("interlock: no trip predicted")
    return "\n".join(lines)


def honesty(run: RunConfig, program: TestProgram, settings: LifeSettings | None = None) -> dict:
    """The shortcut against the full step-by-step simulation of the same program: measured differences."""
    fast = run_life(run, program, settings, shortcut=True)
    full = run_life(run, program, settings, shortcut=False)
    a, b = fast.total.as_dict(), full.total.as_dict()

    def rel(x: float, y: float) -> float:
        return abs(x - y) / abs(y) if y else abs(x - y)

    t = np.asarray(full.thermal.t_s)
    temp_err = 0.0
    for name in ("oil_c", "body_c", "motor_c"):
        ours = np.interp(t, fast.thermal.t_s, getattr(fast.thermal, name))
        temp_err = max(temp_err, float(np.max(np.abs(ours - np.asarray(getattr(full.thermal, name))))))
    trip_a, trip_b = fast.thermal.trip, full.thermal.trip
    out = {
        "program": program.name, "rotations": round(b["revolutions"], 3),
        "damage_spring_error": rel(a["damage_spring"], b["damage_spring"]),
        "damage_damper_error": rel(a["damage_damper"], b["damage_damper"]),
        "peak_travel_error_mm": 1000 * max(abs(a["peak_compression_m"] - b["peak_compression_m"]),
                                           abs(a["peak_rebound_m"] - b["peak_rebound_m"])),
        "temperature_error_c": temp_err,
        "energy_damper_error": rel(a["energy_damper_J"], b["energy_damper_J"]),
        "bottoming_events": [a["bottoming_events"], b["bottoming_events"]],
        "cooling_duty": [fast.cooling_s / fast.thermal.t_s[-1], full.cooling_s / full.thermal.t_s[-1]],
        "trip_s": [trip_a.t_s if trip_a else None, trip_b.t_s if trip_b else None],
        "steady": sorted({s.steady for s in fast.steps}),
        "life_wall_s": round(fast.wall_s, 3), "full_wall_s": round(full.wall_s, 3),
        "goals": HONESTY_GOALS,
    }
    out["damage_error"] = max(out["damage_spring_error"], out["damage_damper_error"])
    out["goals_met"] = (out["damage_error"] <= HONESTY_GOALS["damage"]
                        and out["peak_travel_error_mm"] <= HONESTY_GOALS["peak_travel_mm"]
                        and out["temperature_error_c"] <= HONESTY_GOALS["temperature_c"])
    return out
