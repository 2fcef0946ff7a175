"""A plant whose suspension is an FMU: `camdrum run --plant fmu:MODEL.fmu --fmu-map map.yaml`.

Any FMI 2.0 or 3.0 co-simulation FMU runs behind the emulated drive, through FMPy. The drum
stays ours (its speed from the drive's frequency, its inertia and bearing friction, the motor's
heat, the cooling relays: `DrumPlant`); the FMU is what sits on the cams. Each coupling step the
drum's speed, angle and the road height under the tire go in, the FMU steps, and its outputs
come back: the longitudinal tire force loads the drum (and so the motor's current), the damper's
power heats our damper model, or its temperature goes straight to thermocouple 0 (damper oil).

The map (YAML, `FmuMap`) names the FMU's variables::

    inputs:  {drum_speed: omega, drum_angle: theta, road_height: w}       # each optional
    outputs: {travel: u, tire_fx: Fx, tire_force: Fz, damper_power: P, damper_temperature: T}
    units:   {damper_temperature: K}     # optional: for variables the FMU declares no unit for
    step_ms: 5        # optional: else the FMU's default experiment step, else the PLC cycle

At load the FMU is checked: FMI version, co-simulation support, and for every variable the map
names: that it exists, is a real, has the right causality, and that its unit (the one it
declares, or else the map's `units`) is the one `UNITS` expects (a temperature in K is converted). Each problem is an `FmuError` naming the
variable and the map field.
"""
from __future__ import annotations

import dataclasses
import math
import shutil
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from drive_sim.plant.drum_plant import DrumPlant
from drive_sim.plant.road import road_height
from drive_sim.plant_api import PlantState, Relays
from plc.yamlfile import YamlDoc
from rig.yamlconfig import ConfigError

UNITS = {"drum_speed": ("rad/s",), "drum_angle": ("rad",), "road_height": ("m",), "travel": ("m",),
         "tire_fx": ("N",), "tire_force": ("N",), "damper_power": ("W",), "damper_temperature": ("degC", "K")}
"""The unit each mapped quantity must have, where the FMU declares one (first: the one we use)."""
REALS = ("Real", "Float64", "Float32")


class FmuError(ValueError):
    """An FMU that cannot run behind the drive as mapped; the message names the file and the variable."""


class FmuMapError(ConfigError):
    """An FMU map file that does not validate: file, line and field."""


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class FmuInputs(_Model):
    drum_speed: str | None = None
    """The drum's angular speed [rad/s], mean over the step."""
    drum_angle: str | None = None
    """The drum's angle at the start of the step [rad], growing without wrapping."""
    road_height: str | None = None
    """The cam height under the tire at the start of the step [m] (the run's cams)."""


class FmuOutputs(_Model):
    travel: str | None = None
    """Suspension travel [m], compression positive: recorded, not seen by the PLC."""
    tire_fx: str | None = None
    """Longitudinal tire force on the drum [N]: loads the drum and the motor."""
    tire_force: str | None = None
    """Normal tire force [N]: recorded."""
    damper_power: str | None = None
    """Heat into the damper [W]: drives the damper's thermal model (thermocouples 0 and 1)."""
    damper_temperature: str | None = None
    """Damper oil temperature [°C or K]: thermocouple 0 reads it directly."""


class FmuMap(_Model):
    inputs: FmuInputs = FmuInputs()
    outputs: FmuOutputs = FmuOutputs()
    units: dict[str, str] = {}
    """The unit of a mapped quantity whose FMU variable declares none (PythonFMU's never do), e.g.
    ``{damper_temperature: K}``; one the FMU does declare must agree with it."""
    step_ms: float | None = Field(default=None, gt=0)
    """The coupling step [ms]; None: the FMU's default experiment step, else the PLC cycle."""

    @model_validator(mode="after")
    def _known_units(self) -> "FmuMap":
        for quantity, unit in self.units.items():
            if quantity not in UNITS:
                raise ValueError(f"units.{quantity}: not a mapped quantity (one of {', '.join(UNITS)})")
            if unit not in UNITS[quantity]:
                raise ValueError(f"units.{quantity}: {unit!r}, expected {' or '.join(map(repr, UNITS[quantity]))}")
        return self


EXPORTED_MAP = FmuMap(inputs=FmuInputs(drum_speed="drum_speed", drum_angle="drum_angle"),
                      outputs=FmuOutputs(travel="travel", tire_fx="tire_fx", tire_force="tire_force",
                                         damper_power="damper_power"))
"""The map of an FMU made by `camdrum fmu export` (drive_sim.plant.fmu_slave): used when none is given."""


def load_map(path: str | Path) -> FmuMap:
    """Read and validate an FMU map file; errors name the file, line and field."""
    doc = YamlDoc.load(path, FmuMapError)
    return doc.validate(FmuMap, doc.data if doc.data is not None else {})


@dataclasses.dataclass(frozen=True)
class _Var:
    vr: int
    scale: float
    offset: float


def check_fmu(fmu: str | Path, fmu_map: FmuMap):
    """The FMU's model description, and each mapped quantity's (value reference, scale, offset) to SI;
    FmuError naming the variable for anything that does not fit."""
    from fmpy import read_model_description

    name = Path(fmu).name
    if not Path(fmu).is_file():
        raise FmuError(f"{fmu}: no such FMU file")
    try:
        md = read_model_description(str(fmu))
    except Exception as exc:          # FMPy raises zip, XML and schema errors of its own kinds
        raise FmuError(f"{name}: not a readable FMU ({type(exc).__name__}: {exc})") from None
    if md.fmiVersion not in ("2.0",) and not md.fmiVersion.startswith("3."):
        raise FmuError(f"{name}: FMI {md.fmiVersion}; expected FMI 2.0 or 3.0")
    if md.coSimulation is None:
        raise FmuError(f"{name}: no co-simulation interface (model exchange only); "
                       "export it from its tool as a co-simulation FMU")
    variables = {v.name: v for v in md.modelVariables}
    found: dict[str, _Var] = {}
    for side, causality in (("inputs", "input"), ("outputs", "output")):
        for quantity, var_name in getattr(fmu_map, side).model_dump().items():
            if var_name is None:
                continue
            where = f"{name}: variable {var_name!r} (map {side}.{quantity})"
            var = variables.get(var_name)
            if var is None:
                have = sorted(v.name for v in md.modelVariables if v.causality == causality)
                raise FmuError(f"{where}: the FMU has no such variable; its {side}: {', '.join(have) or 'none'}")
            if var.type not in REALS:
                raise FmuError(f"{where}: is {var.type}, expected a real")
            if var.causality != causality:
                raise FmuError(f"{where}: causality is {var.causality}, expected {causality}")
            unit = var.unit or (var.declaredType.unit if var.declaredType is not None else None)
            expected = UNITS[quantity]
            if unit is not None and unit not in expected:
                raise FmuError(f"{where}: unit {unit!r}, expected {' or '.join(map(repr, expected))}")
            stated = fmu_map.units.get(quantity)
            if unit is not None and stated is not None and stated != unit:
                raise FmuError(f"{where}: the FMU declares unit {unit!r}, the map says {stated!r}")
            unit = unit or stated
            offset = -273.15 if unit == "K" else 0.0
            found[quantity] = _Var(var.valueReference, 1.0, offset)
    if not any(getattr(fmu_map.inputs, q) for q in FmuInputs.model_fields):
        raise FmuError(f"{name}: the map gives the FMU no input (inputs: drum_speed, drum_angle, road_height)")
    return md, found


class FmuPlant(DrumPlant):
    """A `Plant`: the drum and its heat as `DrumPlant`'s, the suspension an FMU stepped by FMPy.

    run: the run file whose drum and cams the road height is taken from (default: the SPEC
    quarter car's). `travel_m`, `tire_force_N` are the FMU's last outputs (None unmapped).
    """

    def __init__(self, fmu: str | Path, fmu_map: FmuMap | str | Path = EXPORTED_MAP, run=None, **kwargs) -> None:
        from fmpy import extract, instantiate_fmu

        super().__init__(run, **kwargs)
        self.fmu_path = Path(fmu)
        self.fmu_map = fmu_map if isinstance(fmu_map, FmuMap) else load_map(fmu_map)
        self.md, self._vars = check_fmu(self.fmu_path, self.fmu_map)
        self.fmi3 = self.md.fmiVersion.startswith("3.")
        default_step = self.md.defaultExperiment.stepSize if self.md.defaultExperiment else None
        self.step_ms: float | None = self.fmu_map.step_ms or (float(default_step) * 1e3 if default_step else None)
        """The coupling step the session takes [ms]; None: the PLC cycle."""
        self._dir = extract(str(self.fmu_path))
        self.fmu = instantiate_fmu(self._dir, self.md, fmi_type="CoSimulation")
        if self.fmi3:
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self._set, self._get = ((self.fmu.setFloat64, self.fmu.getFloat64) if self.fmi3
                                else (self.fmu.setReal, self.fmu.getReal))
        self._fmu_time = 0.0
        self._travel_m: float | None = None
        self.tire_force_N: float | None = None
        self.damper_c: float | None = None
        self._cams = np.asarray(self._packed.cams)
        self._circumference = 2 * math.pi * self.run.drum.radius_m
        ins = [(q, v) for q, v in self._vars.items() if q in FmuInputs.model_fields]
        outs = [(q, v) for q, v in self._vars.items() if q in FmuOutputs.model_fields]
        self._in_names, self._in_vrs = [q for q, _ in ins], [v.vr for _, v in ins]
        self._out = outs

    def prepare(self, max_speed_kmh: float) -> None:
        """Nothing to build before a real-time run: the FMU steps itself (no speed tables)."""

    def _suspension(self, dt_ns: int, a: float, b: float, speed_kmh: float, v_surface: float) -> tuple[float, float]:
        if dt_ns == 0:
            return 0.0, self.tire_fx_N
        dt = dt_ns / 1e9
        given = {"drum_speed": v_surface / self.run.drum.radius_m, "drum_angle": a,
                 "road_height": road_height(a * self.run.drum.radius_m, self._cams, self._circumference)[0]}
        if self._in_vrs:
            self._set(self._in_vrs, [float(given[q]) for q in self._in_names])
        self.fmu.doStep(self._fmu_time, dt)
        self._fmu_time += dt
        values = dict(zip((q for q, _ in self._out), self._get([v.vr for _, v in self._out]))) if self._out else {}
        self._travel_m = values.get("travel")
        self.tire_force_N = values.get("tire_force")
        if "damper_temperature" in values:
            self.damper_c = values["damper_temperature"] + self._vars["damper_temperature"].offset
        fx = values.get("tire_fx", 0.0)
        return values.get("damper_power", 0.0) * dt, fx

    @property
    def travel_m(self) -> float | None:
        """The FMU's travel output after the last step [m]; None when the map gives none."""
        return self._travel_m

    def step(self, t_ns: int, supply_hz: float, relays: Relays) -> PlantState:
        if self._fmu_time == 0.0 and self.t_ns == 0:
            # The first step sets the origin: the FMU's time 0 is the session's, which in real time is a
            # monotonic clock reading, hours from 0, that no FMU should have to step across.
            self.t_ns = t_ns
        state = super().step(t_ns, supply_hz, relays)
        if self.damper_c is None or 0 in self.broken:
            return state
        return dataclasses.replace(state, thermocouples_c=(self.damper_c,) + state.thermocouples_c[1:])

    # -- a harness's snapshot (plc.snapshot): the FMU's state through FMI, ours as a dict ------
    def snapshot_state(self) -> tuple[dict, bytes]:
        if not self.md.coSimulation.canGetAndSetFMUstate or not self.md.coSimulation.canSerializeFMUstate:
            from plc.snapshot import SnapshotError

            raise SnapshotError(f"{self.fmu_path.name}: the FMU cannot save its state "
                                "(canGetAndSetFMUstate/canSerializeFMUstate is not true)")
        handle = self.fmu.getFMUState()
        try:
            data = self.fmu.serializeFMUState(handle)
        finally:
            self.fmu.freeFMUState(handle)
        return dict(self.__dict__), bytes(data)

    def restore_state(self, state: tuple[dict, bytes]) -> None:
        attrs, data = state
        self.__dict__.update(attrs)
        handle = self.fmu.deserializeFMUState(data)
        try:
            self.fmu.setFMUState(handle)
        finally:
            self.fmu.freeFMUState(handle)

    def close(self) -> None:
        """Terminate and free the FMU instance. Its library stays loaded (FMPy's `freeInstance` would
        unload it): a PythonFMU FMU runs inside this very interpreter, and unloading its library
        under live Python objects corrupts the heap at exit."""
        self.fmu.terminate()
        free = self.fmu.fmi3FreeInstance if self.fmi3 else self.fmu.fmi2FreeInstance
        free(self.fmu.component)
        shutil.rmtree(self._dir, ignore_errors=True)
