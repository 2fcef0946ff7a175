"""Drive and plant stepped together at a fixed internal step.

Each step the drive ramps with the load torque of the previous plant step, then
the plant moves at the drive's new output frequency: a one-step lag of the load,
which at 1 ms is far below anything the drive's ramps or the PLC can see.
"""
from __future__ import annotations

from drive_sim.drive import Drive
from drive_sim.plant_api import Plant, PlantState, Relays


class DrivePlant:
    def __init__(self, drive: Drive, plant: Plant, step_ns: int = 1_000_000) -> None:
        if step_ns <= 0:
            raise ValueError(f"step_ns must be positive, got {step_ns}")
        self.drive, self.plant, self.step_ns = drive, plant, step_ns
        self.t_ns = drive.t_ns
        self.state = plant.step(self.t_ns, drive.output_hz, Relays())

    def advance_to(self, t_ns: int, relays: Relays = Relays()) -> PlantState:
        """Step both to `t_ns` [ns] in steps of `step_ns` (the last one shorter if need be)."""
        if t_ns < self.t_ns:
            raise ValueError(f"time went backwards: {t_ns} < {self.t_ns}")
        while self.t_ns < t_ns:
            t = min(self.t_ns + self.step_ns, t_ns)
            self.drive.advance(t, self.state.load_torque_motor_nm)
            self.state = self.plant.step(t, self.drive.output_hz, relays)
            self.t_ns = t
        return self.state

    def rest_to(self, t_ns: int) -> PlantState:
        """Bring both to `t_ns` as `advance_to` does, in one step if nothing moves (the drive stopped
        and the drum standing): waiting for the PLC to start costs no integration."""
        if self.drive.output_hz or self.drive.target_hz or self.state.drum_hz:
            return self.advance_to(t_ns)
        if t_ns < self.t_ns:
            raise ValueError(f"time went backwards: {t_ns} < {self.t_ns}")
        self.drive.advance(t_ns, self.state.load_torque_motor_nm)
        self.state = self.plant.step(t_ns, self.drive.output_hz, Relays())
        self.t_ns = t_ns
        return self.state
