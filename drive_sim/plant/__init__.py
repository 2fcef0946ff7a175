"""The suspension on the drum: run files, the 2-DOF kernel with its effect terms, simulation.

    from drive_sim.plant import load_run, simulate
    result = simulate(load_run("run.yaml"), duration_s=2.0)
"""
from drive_sim.plant.config import EFFECT_IDS, Effects, RunConfig, RunFileError, load_run, parse_run
from drive_sim.plant.simulate import SimResult, simulate

__all__ = ["EFFECT_IDS", "Effects", "RunConfig", "RunFileError", "SimResult", "load_run", "parse_run",
           "simulate"]
