"""The life test's own settings: what the run file and the test program do not say.

The run file (SPEC §6) describes the suspension, the test program its speeds and
rotations. A life prediction also needs the bench's settings (drive ramps, the
technician's temperature limits and cooling), the fatigue inputs (S–N slope and
reference per force) and how hard to look for the steady state. All have defaults;
a YAML file given with ``--settings`` overrides any of them:

```yaml
fatigue:
  damper: {slope: 6, ref_range_N: 800, ref_cycles: 2.0e6}
bottoming_travel_m: 0.028
cooling: {on: true, method: fan, limit_c: 35}
interlock:                                       # TC1..TC4, all four
  - {active: true, lower_c: 10, upper_c: 90}     # damper oil
  - {active: true, lower_c: 10, upper_c: 90}     # damper body
  - {active: false}                              # bench air
  - {active: false}                              # motor casing
```
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from drive_sim.inertial_load import InertialLoadConfig
from drive_sim.plant.drum_plant import DrumThermal
from plc.errors import ConfigError
from plc.yamlfile import YamlDoc


class LifeSettingsError(ConfigError):
    """A life settings file (or a sweep's `life.` value) that does not validate."""

    field_format = " {}:"


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SNCurve(_Model):
    """Basquin S–N line for a force range S: N(S) = ref_cycles · (ref_range_N / S)^slope."""

    slope: float = Field(default=5.0, gt=0)
    """Inverse slope m of the S–N line in log–log [-]."""
    ref_range_N: float = Field(default=1000.0, gt=0)
    """Force range [N] at which the part survives `ref_cycles`."""
    ref_cycles: float = Field(default=1.0e6, gt=0)


class Fatigue(_Model):
    spring: SNCurve = Field(default_factory=SNCurve)
    damper: SNCurve = Field(default_factory=SNCurve)


class Convergence(_Model):
    """When a constant-speed step counts as being in its periodic steady state.

    The state (x1, v1, x2, v2 and the damper-force state) at the same drum angle
    is compared with the one `period` revolutions earlier, for period = 1 up to
    `max_period`; the step is periodic once `consecutive` comparisons in a row are
    within the tolerances. A step that is still not periodic after
    `max_revolutions` is taken as stationary (a chaotic response, e.g. a wheel that
    hops): its last `sample_revolutions` stand for the rest, and the report says so.
    """

    tol_x_m: float = Field(default=1e-5, gt=0)
    tol_v_m_per_s: float = Field(default=1e-3, gt=0)
    tol_force_N: float = Field(default=1.0, gt=0)
    consecutive: int = Field(default=2, ge=1, le=50)
    max_period: int = Field(default=4, ge=1, le=50)
    max_revolutions: int = Field(default=60, ge=2, le=100_000)
    sample_revolutions: int = Field(default=20, ge=1, le=10_000)
    fade_step_K: float = Field(default=2.0, gt=0)
    """With effects.temperature_fade: the damper temperature moves at most this much [K] between two
    re-solves of the fast periodic response (the slow state's time scale)."""

    @model_validator(mode="after")
    def _sample_fits(self) -> "Convergence":
        if self.sample_revolutions > self.max_revolutions:
            raise ValueError("sample_revolutions: must not exceed max_revolutions")
        return self


class Ensemble(_Model):
    """How each step is tested for sensitivity to its entry state.

    `members` runs besides the nominal one each enter every step from their own
    state nudged by up to ±`perturb_x_m` in the two positions and ±`perturb_v_m_per_s`
    in the two velocities (seeded, uniform): 0.1 mm and 1 cm/s, ten times the
    convergence tolerances and below what a real bench repeats (a drive ramp
    nudged by 2e-5 s moves a step's entry by more). A step whose members do not
    agree within `spread_rel` (relative damage) and `spread_peak_m` is reported as
    the ensemble's distribution, not as one number. 0 members: no test (one run).
    `screen_members` run first: when every step of theirs is periodic with the
    nominal period and agrees, the rest are not run (the cost stays flat).
    """

    members: int = Field(default=8, ge=0, le=1000)
    screen_members: int = Field(default=2, ge=1, le=1000)
    """Members run first; the rest only if some step is not periodic and agreed on by all of them."""
    perturb_x_m: float = Field(default=1e-4, ge=0)
    perturb_v_m_per_s: float = Field(default=1e-2, ge=0)
    spread_rel: float = Field(default=0.01, gt=0)
    spread_peak_m: float = Field(default=1e-4, gt=0)
    seed: int = 0


class Histograms(_Model):
    """Fixed bins, so histograms of steps, runs and sweep configurations add up."""

    travel_bin_m: float = Field(default=0.001, gt=0)
    travel_range_m: tuple[float, float] = (-0.06, 0.06)
    velocity_bin_m_per_s: float = Field(default=0.05, gt=0)
    velocity_range_m_per_s: tuple[float, float] = (-3.0, 3.0)
    force_range_bins: int = Field(default=40, ge=2, le=1000)
    """Bins of the rainflow range histograms (from 0 to the largest range)."""

    @model_validator(mode="after")
    def _ranges(self) -> "Histograms":
        for name, width in (("travel_range_m", "travel_bin_m"), ("velocity_range_m_per_s", "velocity_bin_m_per_s")):
            lo, hi = getattr(self, name)
            if hi <= lo:
                raise ValueError(f"{name}: upper end must be above the lower end")
            n = (hi - lo) / getattr(self, width)
            # a range that is no whole number of bins would silently stretch every bin
            if abs(n - round(n)) > 1e-6 * max(1.0, n):
                raise ValueError(f"{name}: [{lo}, {hi}] is {n:.4g} bins of {width} {getattr(self, width)}, "
                                 "expected a whole number")
        return self


class Thermometer(_Model):
    """One thermometer's interlock, as on the temperature screen (network 26)."""

    active: bool = False
    lower_c: float = 10.0
    upper_c: float = 80.0


def _default_interlock() -> tuple[Thermometer, ...]:
    # The damper's two thermometers are watched; bench air and motor casing are not.
    return (Thermometer(active=True), Thermometer(active=True), Thermometer(), Thermometer())


class Cooling(_Model):
    """The cooling screen (network 28): on/off, method, limit."""

    on: bool = True
    method: Literal["air", "fan"] = "air"
    limit_c: float = 40.0

    @model_validator(mode="before")
    @classmethod
    def _yaml_on_key(cls, data: Any) -> Any:
        # YAML 1.1 (PyYAML) reads a bare `on:` key as the boolean True; here it can only mean the switch.
        if isinstance(data, dict) and True in data and "on" not in data:
            data = {("on" if k is True else k): v for k, v in data.items()}
        return data


class Drive(_Model):
    """The drive's ramps (the nfo-sinus profile's factory values)."""

    accel_s_per_50hz: float = Field(default=5.0, gt=0)
    decel_s_per_50hz: float = Field(default=5.0, gt=0)


class LifeSettings(_Model):
    dt_s: float = Field(default=1e-4, gt=0, le=1e-3)
    """Integrator step [s], the plant's default."""
    ramp_chunk_s: float = Field(default=1e-3, gt=0, le=0.05)
    """Speed changes are simulated with the speed held for this long at a time [s]."""
    thermal_step_s: float = Field(default=0.01, gt=0)
    """The full simulation hands heat to the thermal model (and re-decides the relays) this often [s]."""
    road_torque_tau_s: float = Field(default=0.14, ge=0)
    """Lag of the road torque at the motor, as the bench's plant has it (drum inertia against slip) [s]."""
    bottoming_travel_m: float = Field(default=0.025, gt=0)
    """Travel [m, compression] at which the suspension bottoms out; each upward crossing is an event."""
    convergence: Convergence = Field(default_factory=Convergence)
    fatigue: Fatigue = Field(default_factory=Fatigue)
    histograms: Histograms = Field(default_factory=Histograms)
    ensemble: Ensemble = Field(default_factory=Ensemble)
    drive: Drive = Field(default_factory=Drive)
    cooling: Cooling = Field(default_factory=Cooling)
    interlock: tuple[Thermometer, Thermometer, Thermometer, Thermometer] = Field(default_factory=_default_interlock)
    """TC1 damper oil, TC2 damper body, TC3 bench air, TC4 motor casing (the plant's channels)."""
    thermal: DrumThermal = Field(default_factory=DrumThermal)
    mechanics: InertialLoadConfig = Field(default_factory=InertialLoadConfig)

    @model_validator(mode="after")
    def _dt_fits(self) -> "LifeSettings":
        if self.ramp_chunk_s < self.dt_s:
            raise ValueError("ramp_chunk_s: must be at least one integrator step dt_s")
        return self

    def with_values(self, values: dict[str, Any]) -> "LifeSettings":
        """A copy with dotted-path values replaced (``"cooling.limit_c"``, ``"interlock.0.upper_c"``)."""
        data = json.loads(self.model_dump_json())  # lists, not tuples, so items can be replaced
        for path, value in values.items():
            node: Any = data
            parts = path.split(".")
            for part in parts[:-1]:
                node = node[int(part)] if isinstance(node, list) else node[part]
            last = parts[-1]
            if isinstance(node, list):
                node[int(last)] = value
            elif last not in node:
                raise KeyError(path)
            else:
                node[last] = value
        return LifeSettings.model_validate(data)


def parse_settings(text: str, file: str = "<string>") -> LifeSettings:
    doc = YamlDoc(text, file, LifeSettingsError)
    return doc.validate(LifeSettings, doc.data or {})


def load_settings(path: str | Path | None) -> LifeSettings:
    """Settings from a YAML file, or the defaults for None."""
    if path is None:
        return LifeSettings()
    doc = YamlDoc.load(path, LifeSettingsError)
    return doc.validate(LifeSettings, doc.data or {})
