"""`camdrum bench life [--json]`: how fast a whole life test goes, and how honest the shortcut is.

- life_100k_rotations_s: wall time of `life/programs/life_100k.yaml` (100,000
  rotations over the seven speeds, twice round, about 14.5 h of test) on the SPEC
  quarter car (point tire); goal ≤ 20 s. The same on the front-fork example with
  the 180-ray area tire (`..._area180_s`), where the chaotic steps are sampled.
- full_vs_life_*: `life/programs/life_reduced.yaml` (840 rotations, the same seven
  speeds) with the shortcut and simulated revolution by revolution; the relative
  damage difference (goal ≤ 1 %), peak travel [mm] (≤ 0.1) and the largest
  temperature difference along the curve [°C] (≤ 0.5).
- life_100k_rotations_s is the whole of what `camdrum life` runs: the nominal run and the
  ensemble's screen of nudged entry states (all of its steps periodic, so no more).
- periodic_damage_error_vs_reference: `life_reduced` on the point tire against
  `life.reference` (written apart from the engine), largest relative damage error (goal ≤ 1 %).
- chaotic_band_covers_reference: the SPEC quarter car with wheel lift on 35 then 20
  km/h; the share of 20 reference runs, each with the drive ramp nudged by k·2e-5 s, whose
  damper damage falls inside the ensemble's 5–95 % band (goal ≥ 0.9).
- fade_damage_error: the point tire with a heating damper (α 0.003/K, C 400 J/K, G 2 W/K)
  at 12 and 25 km/h against the reference, which integrates the fade continuously (goal ≤ 5 %).
Each timing follows a warm-up run that loads the compiled kernel; wall and CPU time are
both given, since other work on the machine stretches the wall time.
"""
from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from drive_sim.plant.config import load_run
from life.reference import reference
from life.settings import Ensemble, LifeSettings
from life.report import HONESTY_GOALS, honesty
from life.steady import run_ensemble, run_life
from networks.program_file import load_program, parse_program
from plc.bench import print_figures

HERE = Path(__file__).parent
EXAMPLES = HERE.parent / "drive_sim" / "plant" / "examples"
WARMUP = "name: warm-up\nsteps:\n  - {speed_kmh: 12, rotations: 3}\n"


CHAOTIC = "name: chaotic\nsteps:\n  - {speed_kmh: 35, rotations: 80}\n  - {speed_kmh: 20, rotations: 40}\n"
FADE = {"effects.temperature_fade.alpha_per_K": 0.003, "effects.temperature_fade.C_J_per_K": 400.0,
        "effects.temperature_fade.G_W_per_K": 2.0}
FADE_PROGRAM = "name: fade\nsteps:\n  - {speed_kmh: 12, rotations: 300}\n  - {speed_kmh: 25, rotations: 300}\n"


def _rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b) if b else abs(a - b)


def against_reference(run, program) -> dict:
    """Largest relative damage error of `camdrum life` against the independent reference, and both walls."""
    t0 = time.perf_counter()
    ens = run_ensemble(run, program)
    t1 = time.perf_counter()
    ref = reference(run, program)
    t2 = time.perf_counter()
    d = ens.nominal.total.as_dict()
    return {"damage_error": max(_rel(d["damage_spring"], ref.damage_spring), _rel(d["damage_damper"], ref.damage_damper)),
            "peak_error_mm": abs(d["peak_compression_m"] - ref.peak_compression_m) * 1000,
            "life_s": round(t1 - t0, 2), "reference_s": round(t2 - t1, 2)}


def chaotic_coverage(runs: int = 20) -> dict:
    """Share of reference runs with a nudged drive ramp whose damper damage the ensemble's band holds."""
    from life.cli import default_run
    from life.report import ensemble_report

    run, program = default_run(), parse_program(CHAOTIC)
    # 13 entry states: more than the default's 9, since the figure is the band's coverage itself
    rep = ensemble_report(run_ensemble(run, program, LifeSettings(ensemble=Ensemble(members=12))))
    band = rep["total"]["bands"]["damage_damper"]
    refs = [reference(run, program, ramp_s_per_50hz=5.0 + 2e-5 * k).damage_damper for k in range(1, runs + 1)]
    inside = sum(band["p5"] <= r <= band["p95"] for r in refs)
    return {"share": inside / runs, "band": [band["p5"], band["median"], band["p95"]],
            "reference_min_max": [min(refs), max(refs)], "regimes": [s["regime"] for s in rep["steps"]]}


def _life_100k(run_file: str) -> dict:
    run = load_run(EXAMPLES / run_file)
    run_life(run, parse_program(WARMUP))
    cpu0 = time.process_time()
    ens = run_ensemble(run, load_program(HERE / "programs" / "life_100k.yaml"))
    result = ens.nominal
    cpu = time.process_time() - cpu0
    sim = sum(s.simulated_revolutions for s in result.steps)
    return {"wall_s": round(ens.wall_s, 2), "cpu_s": round(cpu, 2), "entry_states": len(ens.all), "simulated_revolutions": round(sim, 1),
            "rotations": round(result.total.revolutions), "test_h": round(result.thermal.t_s[-1] / 3600, 2),
            "stationary_steps": sum(s.steady == "stationary" for s in result.steps)}


def _sig(x: float) -> float:
    return float(f"{x:.3g}")


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="camdrum bench life", description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--quick", action="store_true",
                    help="the point tire only: no 180-ray run, and none of the reference figures (minutes of full runs)")
    args = ap.parse_args(argv)
    point = _life_100k("quarter_car.yaml")
    check = honesty(load_run(EXAMPLES / "quarter_car.yaml"), load_program(HERE / "programs" / "life_reduced.yaml"))
    figures = {
        "life_100k_rotations_s": point["wall_s"],
        "life_100k_rotations_cpu_s": point["cpu_s"],
        "life_100k_simulated_revolutions": point["simulated_revolutions"],
        "life_100k_test_hours": point["test_h"],
        "life_100k_entry_states": point["entry_states"],
    }
    if not args.quick:
        area = _life_100k("front_fork.yaml")
        figures |= {"life_100k_rotations_area180_s": area["wall_s"],
                    "life_100k_rotations_area180_cpu_s": area["cpu_s"],
                    "life_100k_area180_simulated_revolutions": area["simulated_revolutions"],
                    "life_100k_area180_stationary_steps": area["stationary_steps"]}
    full_per_rev = check["full_wall_s"] / check["rotations"]
    figures |= {
        "full_vs_life_damage_error": _sig(check["damage_error"]),
        "full_vs_life_peak_travel_mm": _sig(check["peak_travel_error_mm"]),
        "full_vs_life_temp_error_c": _sig(check["temperature_error_c"]),
        "full_vs_life_energy_error": _sig(check["energy_damper_error"]),
        "check_rotations": check["rotations"], "check_life_wall_s": check["life_wall_s"],
        "check_full_wall_s": check["full_wall_s"],
        "full_100k_projected_s": round(full_per_rev * 100_000, 0),
        "load_average_1min": round(os.getloadavg()[0], 2),
        "goals": {"life_100k_rotations_s": 20.0, "full_vs_life_damage_error": HONESTY_GOALS["damage"],
                  "full_vs_life_peak_travel_mm": HONESTY_GOALS["peak_travel_mm"],
                  "full_vs_life_temp_error_c": HONESTY_GOALS["temperature_c"]},
    }
    if args.quick:
        print_figures(figures, args.json)
        return 0
    periodic = against_reference(load_run(EXAMPLES / "quarter_car.yaml"),
                                 load_program(HERE / "programs" / "life_reduced.yaml"))
    fade = against_reference(load_run(EXAMPLES / "quarter_car.yaml").with_values(FADE), parse_program(FADE_PROGRAM))
    chaos = chaotic_coverage()
    figures |= {
        "periodic_damage_error_vs_reference": _sig(periodic["damage_error"]),
        "periodic_peak_error_vs_reference_mm": _sig(periodic["peak_error_mm"]),
        "periodic_life_s": periodic["life_s"], "periodic_reference_s": periodic["reference_s"],
        "chaotic_band_covers_reference": chaos["share"],
        "chaotic_damage_band": [_sig(x) for x in chaos["band"]],
        "chaotic_reference_damage_min_max": [_sig(x) for x in chaos["reference_min_max"]],
        "chaotic_regimes": chaos["regimes"],
        "fade_damage_error": _sig(fade["damage_error"]),
        "fade_life_s": fade["life_s"], "fade_reference_s": fade["reference_s"],
    }
    figures["goals"] |= {"periodic_damage_error_vs_reference": 0.01, "chaotic_band_covers_reference": 0.9,
                         "fade_damage_error": 0.05}
    print_figures(figures, args.json)
    return 0
