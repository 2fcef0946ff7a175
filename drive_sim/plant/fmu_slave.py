"""The suspension of a run file as an FMI 2.0 co-simulation slave (PythonFMU): what `camdrum fmu export` packs.

The FMU takes the drum as its inputs and gives the suspension's answer as its outputs:

| variable | causality | unit | what |
|---|---|---|---|
| drum_speed | input | rad/s | the drum's angular speed over the step |
| drum_angle | input | rad | the drum's angle at the start of the step |
| travel | output | m | suspension travel, compression positive (the last kernel step's) |
| tire_force | output | N | the tire's normal force on the cams (the last kernel step's) |
| tire_fx | output | N | the tire's longitudinal force on the drum, mean over the step |
| damper_power | output | W | heat into the damper (damping and seal friction), mean over the step |

The road (the cams) is the run file's, so the FMU needs no road height input. Inside, the
suspension kernel runs at its own step (`SuspensionKernel`, as the bench plant's stepped mode);
its state is exposed as local variables, so FMI's get/set FMU state saves and restores all of it.
The run file travels in the FMU's resources as `run.yaml`.
"""
from __future__ import annotations

from pathlib import Path

from pythonfmu import Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.default_experiment import DefaultExperiment

from drive_sim.plant import quarter_car as qc
from drive_sim.plant.config import load_run
from drive_sim.plant.drum_plant import SuspensionKernel
from drive_sim.plant.params import pack
from drive_sim.plant.simulate import DEFAULT_DT_S

RUN_RESOURCE = "run.yaml"
DEFAULT_STEP_S = 0.01
"""The coupling step the FMU proposes (DefaultExperiment stepSize): the bench plant's 10 ms."""


class CamDrumSuspension(Fmi2Slave):
    author = "Cam Drum soft-PLC"
    description = "A suspension on the Cam Drum's cams (quarter car, fork or swingarm with its tire)"
    default_experiment = DefaultExperiment(start_time=0.0, step_size=DEFAULT_STEP_S)

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        run = load_run(Path(self.resources) / RUN_RESOURCE)
        # The run's own effects, as DrumPlant(run=RUN.yaml) takes them.
        self._kernel = SuspensionKernel(pack(run), run.drum.radius_m, round(DEFAULT_DT_S * 1e9))
        self.drum_speed = 0.0
        self.drum_angle = 0.0
        self.travel = self.tire_force = self.tire_fx = self.damper_power = 0.0
        for name in ("drum_speed", "drum_angle"):
            self.register_variable(Real(name, start=0.0, causality=Fmi2Causality.input))
        for name in ("travel", "tire_force", "tire_fx", "damper_power"):
            # Exact start values: the outputs are 0 before the first step (and so not initial unknowns).
            self.register_variable(Real(name, start=0.0, causality=Fmi2Causality.output, initial=Fmi2Initial.exact))
        kernel = self._kernel
        for i in range(qc.Y_SIZE):
            self.register_variable(Real(f"state.y{i}", causality=Fmi2Causality.local,
                                        getter=lambda i=i: float(kernel.y[i]),
                                        setter=lambda v, i=i: kernel.y.__setitem__(i, v)))
        for i in range(len(kernel.jprev)):
            self.register_variable(Real(f"state.jprev{i}", causality=Fmi2Causality.local,
                                        getter=lambda i=i: float(kernel.jprev[i]),
                                        setter=lambda v, i=i: kernel.jprev.__setitem__(i, v)))
        self.register_variable(Integer("state.carry_ns", causality=Fmi2Causality.local,
                                       variability=Fmi2Variability.discrete,
                                       getter=lambda: kernel.carry_ns,
                                       setter=lambda v: setattr(kernel, "carry_ns", int(v))))
        self.register_variable(Real("state.tire_fx_N", causality=Fmi2Causality.local,
                                    getter=lambda: kernel.tire_fx_N,
                                    setter=lambda v: setattr(kernel, "tire_fx_N", v)))

    def do_step(self, current_time: float, step_size: float) -> bool:
        kernel = self._kernel
        energy, fx = kernel.advance(round(step_size * 1e9), self.drum_angle, self.drum_speed * kernel.radius_m)
        self.travel, self.tire_force = kernel.travel_m, kernel.tire_force_N
        self.tire_fx = kernel.tire_fx_N if fx is None else fx
        self.damper_power = energy / step_size if step_size > 0 else 0.0
        return True
