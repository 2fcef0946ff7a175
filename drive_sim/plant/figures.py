"""Regenerate the figures and the formulation table of docs/plant.md.

    python -m drive_sim.plant.figures [docs/img]
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from drive_sim.plant.config import load_run
from drive_sim.plant.rigs import pack_geometry, rig_geometry, rig_jacobian
from drive_sim.plant.simulate import simulate
from drive_sim.plant.tire import ray_angles, tire_area

EXAMPLES = Path(__file__).parent / "examples"


def _save(fig, path: Path) -> None:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _one_bump(run, height_m=0.05, kmh=None):
    cam = run.cams[0].model_copy(update={"height_m": height_m})
    drum = run.drum if kmh is None else run.drum.model_copy(update={"speed_kmh": kmh})
    return run.model_copy(update={"cams": [cam], "drum": drum})


def formulation_table() -> str:
    """Markdown: exact vs lever travel, kinematics alone and simulated over one bump."""
    lines = ["| rig | bump [mm] | peak travel exact [mm] | lever [mm] | max abs difference [mm] "
             "| kinematic u(x2) exact / J0·x2 |", "|---|---|---|---|---|---|"]
    for name in ("front_fork", "swingarm"):
        run = load_run(EXAMPLES / f"{name}.yaml")
        code, g = pack_geometry(run.rig)
        jac = np.zeros((3, 2))
        rig_jacobian(code, g, 0.0, 0.0, jac)
        for h in (0.01, 0.03, 0.05):
            res = {}
            for form in ("exact", "lever"):
                r = _one_bump(run, h)
                r = r.model_copy(update={"rig": r.rig.model_copy(update={"formulation": form})})
                res[form] = simulate(r, 1.0).travel
            kin = rig_geometry(code, g, 0.0, h)[0] / (jac[0, 1] * h)
            lines.append(f"| {name} | {h * 1000:.0f} | {res['exact'].max() * 1000:.2f} | "
                         f"{res['lever'].max() * 1000:.2f} | {np.abs(res['exact'] - res['lever']).max() * 1000:.3f} | "
                         f"{kin:.4f} |")
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(argv[0] if argv else "docs/img")
    out.mkdir(parents=True, exist_ok=True)
    qc = load_run(EXAMPLES / "quarter_car.yaml")
    one = _one_bump(qc)

    # Enveloping: the area tire feels the bump before the wheel centre reaches it.
    point = simulate(one, 0.5)
    area = simulate(one, 0.5, effects={"tire_enveloping": {}})
    fig, ax = plt.subplots(figsize=(8, 3.2))
    ax.plot(point.t, point.tire_force, label="point contact")
    ax.plot(area.t, area.tire_force, label="180-ray area tire")
    ax.axvline(1.2 / (12 / 3.6), color="k", ls=":", label="bump reaches wheel centre")
    ax.set_xlim(0.25, 0.45)
    ax.set(xlabel="time [s]", ylabel="tire force from equilibrium [N]", title="50 mm bump at 12 km/h")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    _save(fig, out / "plant_enveloping.png")

    # Wheel lift at 45 km/h.
    lift = simulate(_one_bump(qc, kmh=45.0), 0.6, effects={"wheel_lift": {}, "tire_enveloping": {}})
    fig, ax = plt.subplots(2, 1, figsize=(8, 4.5), sharex=True)
    ax[0].plot(lift.t, lift.tire_force)
    ax[0].axhline(-lift.n_eq, color="r", ls="--", label="−N_eq")
    ax[0].set(ylabel="tire force [N]", title="50 mm bump at 45 km/h, wheel lift on")
    ax[0].legend(fontsize=8)
    ax[1].plot(lift.t, lift.travel * 1000, label="travel [mm]")
    ax[1].fill_between(lift.t, 0, 1, where=lift.contact == 0, transform=ax[1].get_xaxis_transform(),
                       alpha=0.2, color="r", label="airborne")
    ax[1].set(xlabel="time [s]", ylabel="travel [mm]")
    ax[1].legend(fontsize=8)
    for a in ax:
        a.grid(alpha=0.3)
    _save(fig, out / "plant_wheel_lift.png")

    # The ray stair-step: stiffness dA/dδ, naive ray sum vs interpolated contact edge.
    phi = ray_angles(180)
    sin, cos = np.sin(phi), np.cos(phi)
    d = np.linspace(0.0005, 0.004, 701)
    scratch = np.zeros((3, 180))
    empty = np.zeros((0, 3))
    a = np.array([tire_area(x, 0.0, 0.0, empty, 0.5305, False, 0.36, 0.054, sin, cos, False, scratch)[0] for x in d])
    naive = np.array([np.clip(0.36 - (0.36 - x) / cos, 0, 0.054).sum() * (0.36 - 0.027) * np.pi / 180 for x in d])
    fig, ax = plt.subplots(figsize=(8, 3.2))
    ax.plot(d[1:] * 1000, np.diff(naive) / np.diff(d), label="Σ ΔT·Δφ (thesis)")
    ax.plot(d[1:] * 1000, np.diff(a) / np.diff(d), label="interpolated edge (ours)")
    ax.set(xlabel="tire deflection [mm]", ylabel="dA/dδ [m²/m]", title="Area-tire stiffness on a flat road")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    _save(fig, out / "plant_ray_stairstep.png")

    # Exact vs lever over a 50 mm bump (front fork).
    ff = _one_bump(load_run(EXAMPLES / "front_fork.yaml"))
    fig, ax = plt.subplots(figsize=(8, 3.2))
    for form in ("exact", "lever"):
        r = ff.model_copy(update={"rig": ff.rig.model_copy(update={"formulation": form})})
        res = simulate(r, 1.0)
        ax.plot(res.t, res.travel * 1000, label=form)
    ax.set(xlabel="time [s]", ylabel="travel [mm]", title="Front fork, 50 mm bump at 12 km/h: exact vs lever")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    _save(fig, out / "plant_formulations.png")

    print(formulation_table())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
