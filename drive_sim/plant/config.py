"""Run files (SPEC §6): the rig, the drum, the cams, the sensor and the effects.

`load_run(path)` reads a YAML run file into a validated `RunConfig`. Every error
names the file, the line and the field (``rig.tire.k_N_per_m``) and says what was
expected. The SPEC §6 `quarter_car` example is read exactly as written; the other
rig types (`front_fork`, `swingarm`) and the `effects` and `free` blocks are ours.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, model_validator

from rig.yamlconfig import ConfigError
from plc.yamlfile import YamlDoc

G = 9.81
"""Gravity [m/s²], used only for the static tire load N_eq."""


class RunFileError(ConfigError):
    """A run file that cannot be used: carries `file`, `line` and `field`."""


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


# --- components -------------------------------------------------------------------

class LinearSpring(_Model):
    """Linear coil or air spring, force = k·travel (thesis §2.3, linear choice)."""

    k_N_per_m: float = Field(gt=0)


class TableSpring(_Model):
    """Spring dyno curve: force vs travel, compression and rebound branches (thesis §2.3).

    Travel values are spring compressions [m] from the free length; the estimated
    initial (static) compression is subtracted so that zero travel is equilibrium.
    """

    compression_travel_m: list[float] = Field(min_length=2)
    compression_force_N: list[float] = Field(min_length=2)
    rebound_travel_m: list[float] = Field(min_length=2)
    rebound_force_N: list[float] = Field(min_length=2)
    initial_compression_m: float = 0.0

    @model_validator(mode="after")
    def _check(self) -> "TableSpring":
        for branch in ("compression", "rebound"):
            x = getattr(self, f"{branch}_travel_m")
            f = getattr(self, f"{branch}_force_N")
            if len(x) != len(f):
                raise ValueError(f"{branch}_travel_m and {branch}_force_N must have equal length")
            if any(b <= a for a, b in zip(x, x[1:])):
                raise ValueError(f"{branch}_travel_m must be strictly increasing")
        return self


class LinearDamper(_Model):
    """Two-coefficient damper (thesis §2.4): compression while travel velocity > 0."""

    c_compression_Ns_per_m: float = Field(ge=0)
    c_rebound_Ns_per_m: float = Field(ge=0)


class TableDamper(_Model):
    """Damper dyno table (thesis §2.4): ~36 forces at velocities −1..+1 m/s (rebound negative)."""

    velocity_m_per_s: list[float] = Field(min_length=3)
    force_N: list[float] = Field(min_length=3)

    @model_validator(mode="after")
    def _check(self) -> "TableDamper":
        if len(self.velocity_m_per_s) != len(self.force_N):
            raise ValueError("velocity_m_per_s and force_N must have equal length")
        v = self.velocity_m_per_s
        if any(b <= a for a, b in zip(v, v[1:])):
            raise ValueError("velocity_m_per_s must be strictly increasing")
        return self


class Tire(_Model):
    """Tire (thesis §2.5): point contact, the 180-ray area model, or its volume variant.

    `k_N_per_m` is the linear (point) stiffness; it also sets the static deflection
    N_eq/k2 that raises the road. `k_area_N_per_m2` / `k_volume_N_per_m3` are the
    area/volume stiffnesses; left out, they are derived so that the area tire has the
    point tire's stiffness at equilibrium on a flat road.
    """

    model: Literal["point", "area", "volume"] = "point"
    k_N_per_m: float = Field(gt=0)
    c_Ns_per_m: float = Field(ge=0)
    radius_m: float = Field(gt=0)
    section_radius_m: float | None = Field(default=None, gt=0)
    """r_tire: the tire's cross-section radius [m] (max radial compression); default 0.15·radius."""
    k_area_N_per_m2: float | None = Field(default=None, gt=0)
    k_volume_N_per_m3: float | None = Field(default=None, gt=0)
    rays: int = Field(default=180, ge=8, le=2000)
    lift: bool = False
    """Wheel lift (thesis §2.6): force never below −N_eq, exactly −N_eq while airborne."""
    frame_coupling: bool = False
    """Eq. 1.25: shift the road seen by the tire with the sprung mass's rotation."""
    rolling_resistance: float = Field(default=0.015, ge=0)
    """Rolling-resistance coefficient [-], loads the drum (coupling only)."""

    @property
    def r_tire(self) -> float:
        return self.section_radius_m if self.section_radius_m is not None else 0.15 * self.radius_m


Spring = Annotated[Union[LinearSpring, TableSpring], Field(union_mode="left_to_right")]
Damper = Annotated[Union[LinearDamper, TableDamper], Field(union_mode="left_to_right")]


# --- rigs -------------------------------------------------------------------------

class _RigBase(_Model):
    m1_kg: float = Field(gt=0)
    m2_kg: float = Field(gt=0)
    spring: Spring
    damper: Damper
    tire: Tire


class QuarterCar(_RigBase):
    """SPEC §5's conventional 2-DOF, exactly as written (the reference rig)."""

    type: Literal["quarter_car"]

    def static_tire_load_N(self) -> float:
        """N_eq = (m1 + m2)·g [N]: the whole weight rests on the tire."""
        return (self.m1_kg + self.m2_kg) * G


class FrontFork(_RigBase):
    """Front fork on the rig's rotating beam (thesis §2.2.1, our planar reading).

    The beam turns about the pivot on the drum structure (origin). The sprung
    mass's centre of gravity sits at radius `l2_m`, the fork's top mount at radius
    `l1_m` along the beam, whose rest angle to the horizontal is `alpha0_deg`. The
    fork, rigid with the beam, points down at `gamma0_deg` to the vertical at rest;
    `l3_m` is its rest length from the top mount to the wheel centre.
    """

    type: Literal["front_fork"]
    l1_m: float = Field(gt=0)
    l2_m: float = Field(gt=0)
    l3_m: float = Field(gt=0)
    alpha0_deg: float = 0.0
    gamma0_deg: float = 20.0
    formulation: Literal["exact", "lever"] = "exact"

    def static_tire_load_N(self) -> float:
        """N_eq from the moment balance about the beam pivot (cf. eq. 1.18) [N]."""
        a0, g0 = math.radians(self.alpha0_deg), math.radians(self.gamma0_deg)
        x_wheel = self.l1_m * math.cos(a0) + self.l3_m * math.sin(g0)
        return self.m2_kg * G + self.m1_kg * G * self.l2_m * math.cos(a0) / x_wheel


class Swingarm(_RigBase):
    """Rear swingarm with coilover (thesis §2.2.2, our planar reading).

    The frame (sprung mass, CoG at radius `l2_m`) turns about the beam pivot at the
    origin. Hardpoints in the frame's rest coordinates [m]: swingarm pivot `a`,
    upper shock mount `s`; on the swingarm: lower shock mount `b`, wheel centre `c`.
    """

    type: Literal["swingarm"]
    l2_m: float = Field(gt=0)
    a_m: tuple[float, float]
    b_m: tuple[float, float]
    c_m: tuple[float, float]
    s_m: tuple[float, float]
    formulation: Literal["exact", "lever"] = "exact"

    def static_tire_load_N(self) -> float:
        """N_eq from the moment balance about the beam pivot (cf. eq. 1.19) [N]."""
        return self.m2_kg * G + self.m1_kg * G * self.l2_m / self.c_m[0]

    @model_validator(mode="after")
    def _check(self) -> "Swingarm":
        if self.c_m[0] <= 0:
            raise ValueError("c_m: the wheel centre must lie at positive x (ahead of the beam pivot)")
        return self


Rig = Annotated[Union[QuarterCar, FrontFork, Swingarm], Field(discriminator="type")]


# --- drum, cams, sensor -------------------------------------------------------------

class Drum(_Model):
    speed_kmh: float = Field(ge=0)
    radius_m: float = Field(default=0.5305, gt=0)
    curvature: bool = False
    """Let the road fall away with the drum's curvature under the tire (area tire)."""


class Cam(_Model):
    """A bump bolted on the drum: `cosine` per SPEC §5 (h/2·(1 − cos(2π(s − s0)/L)))."""

    shape: Literal["cosine"] = "cosine"
    height_m: float
    length_m: float = Field(gt=0)
    s0_m: float = Field(ge=0)


class Sensor(_Model):
    """What is known about the recording: its sample rate [Hz] (the default output rate of the CLI)."""

    rate_hz: float = Field(default=500.0, gt=0)


# --- effects (the discovery's terms, all off unless listed) ----------------------

class CoulombFriction(_Model):
    """Seal/bushing friction F_c·tanh(v/v_eps) against the travel velocity."""

    F_c_N: float = Field(ge=0)
    v_eps_m_per_s: float = Field(default=0.005, gt=0)


class GasSpring(_Model):
    """Air/gas progression p0A·((L/(L − u))^γ − 1) on top of the spring."""

    p0A_N: float = Field(ge=0)
    L_m: float = Field(gt=0)
    gamma: float = Field(default=1.4, gt=0)


class BumpStop(_Model):
    """Extra stiffness k·(u − x0) + k3·(u − x0)³ beyond compression travel x0."""

    k_N_per_m: float = Field(ge=0)
    x0_m: float
    k3_N_per_m3: float = Field(default=0.0, ge=0)


class DamperCompliance(_Model):
    """Series stiffness k_s: the damper force follows c·v through a first-order lag c/k_s."""

    k_s_N_per_m: float = Field(gt=0)


class TemperatureFade(_Model):
    """Damping scaled by 1 − α·(T − T0); T from dissipated energy, C and cooling G."""

    alpha_per_K: float = Field(ge=0)
    C_J_per_K: float = Field(gt=0)
    G_W_per_K: float = Field(ge=0)
    T0_C: float = 20.0


class TireDamping(_Model):
    c_Ns_per_m: float = Field(ge=0)


class WheelLift(_Model):
    pass


class FrameCoupling(_Model):
    """Road shift in the tire frame: −gain·x1 (quarter car) or gain × eq. 1.25 (rigs)."""

    gain: float = 1.0


class TireEnveloping(_Model):
    """A tire that wraps the bump: the area (or volume) tire, or a point tire on an effective road.

    `area`/`volume`: the thesis's ray tire; `k_area_N_per_m2` is the area stiffness [N/m²] (or
    with "volume" the volume stiffness [N/m³]), derived from k2 if absent. `ring`: the point
    tire on the effective road of a rigid ring of `ring_radius_m` with a footprint of
    `footprint_m` (`road.effective_road`): no ray model, the same cost as a point tire.
    """

    model: Literal["area", "volume", "ring"] = "area"
    k_area_N_per_m2: float | None = Field(default=None, gt=0)
    section_radius_m: float | None = Field(default=None, gt=0)
    """How deep the rays may compress (r_tire); left out, the tire's own. A stiffer carcass wraps less
    and reaches further ahead: the discovery fits it."""
    ring_radius_m: float = Field(default=0.0, ge=0)
    footprint_m: float = Field(default=0.0, ge=0)


class SpeedError(_Model):
    factor: float = Field(gt=0)


class SensorLag(_Model):
    tau_s: float = Field(ge=0)


DATA_TERM_NAMES = ("x", "v", "sign(v)", "x*sign(v)", "x*v", "x^2", "x^3", "|v|*v", "x*|v|", "|v|")
"""The data-driven force terms the kernel knows (x travel [m], v its rate [m/s]); see quarter_car."""


class DataTerms(_Model):
    """Suspension-force terms proposed by the discovery's sparse regression: Σ c·φ(x, v) [N].

    `terms` maps a term of DATA_TERM_NAMES to its coefficient [N per unit of the term].
    """

    terms: dict[str, float] = Field(default_factory=dict)
    v_eps_m_per_s: float = Field(default=0.005, gt=0)

    @model_validator(mode="after")
    def _check(self) -> "DataTerms":
        unknown = sorted(set(self.terms) - set(DATA_TERM_NAMES))
        if unknown:
            raise ValueError(f"unknown data terms {unknown}; expected some of {list(DATA_TERM_NAMES)}")
        return self


class RoadHarmonics(_Model):
    """Road height a_k·cos(kθ) + b_k·sin(kθ) [m] at drum angle θ: an eccentric (order 1) or oval drum."""

    c1_m: float = 0.0
    s1_m: float = 0.0
    c2_m: float = 0.0
    s2_m: float = 0.0
    c3_m: float = 0.0
    s3_m: float = 0.0


class Effects(_Model):
    coulomb_friction: CoulombFriction | None = None
    gas_spring: GasSpring | None = None
    bump_stop: BumpStop | None = None
    damper_compliance: DamperCompliance | None = None
    temperature_fade: TemperatureFade | None = None
    tire_damping: TireDamping | None = None
    wheel_lift: WheelLift | None = None
    frame_coupling: FrameCoupling | None = None
    tire_enveloping: TireEnveloping | None = None
    speed_error: SpeedError | None = None
    sensor_lag: SensorLag | None = None
    data_terms: DataTerms | None = None
    road_harmonics: RoadHarmonics | None = None

    def merged(self, other: "Effects | None") -> "Effects":
        """These effects with `other`'s set entries taking precedence."""
        if other is None:
            return self
        data = self.model_dump()
        data.update({k: v for k, v in other.model_dump().items() if v is not None})
        return Effects.model_validate(data)


EFFECT_IDS = tuple(k for k in Effects.model_fields if k not in ("data_terms", "road_harmonics"))
"""The SPEC §6 effect ids; `data_terms` and `road_harmonics` carry data-driven extensions."""


# --- measured inputs (base-excited rigs, force inputs) ---------------------------------

class BaseInput(_Model):
    """A measured base (road) displacement [m, up positive] from a column of the recording.

    It replaces the drum and its cams: the tire sits on a road at this height.
    """

    column: str = Field(min_length=1)


class ForceInput(_Model):
    """A measured force between the sprung and unsprung masses: gain_N × the column's value.

    Positive pushes the sprung mass up and the unsprung mass down (like a compressed spring).
    """

    column: str = Field(min_length=1)
    gain_N: float = 1.0


# --- the run ------------------------------------------------------------------------

class RunConfig(_Model):
    rig: Rig
    drum: Drum | None = None
    """The drum; left out when a measured `base` displacement drives the rig."""
    cams: list[Cam] = Field(default_factory=list)
    base: BaseInput | None = None
    forces: list[ForceInput] = Field(default_factory=list)
    sensor: Sensor = Field(default_factory=Sensor)
    effects: Effects = Field(default_factory=Effects)
    free: list[str] = Field(default_factory=list)
    """Parameter paths the run file marks as free for fitting, e.g. "rig.tire.k_N_per_m"."""

    @model_validator(mode="after")
    def _check_free(self) -> "RunConfig":
        for path in self.free:
            try:
                value = self.get_value(path)
            except (KeyError, AttributeError, IndexError, ValueError):
                raise ValueError(f"free: {path!r} names no parameter of this run") from None
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                raise ValueError(f"free: {path!r} is not a number")
        if self.drum is None and self.base is None:
            raise ValueError("drum: missing; a run needs a drum (with cams) or a measured base: {column: ...}")
        if self.base is not None and self.cams:
            raise ValueError("cams: a run driven by a measured base displacement has no cams")
        if self.drum is None:
            return self
        circumference = 2 * math.pi * self.drum.radius_m
        for i, cam in enumerate(self.cams):
            if cam.s0_m + cam.length_m > circumference:
                raise ValueError(f"cams.{i}: ends at {cam.s0_m + cam.length_m:.3f} m, beyond the "
                                 f"drum circumference {circumference:.3f} m")
        return self

    def get_value(self, path: str) -> Any:
        """The value at a dotted path, e.g. "rig.tire.k_N_per_m" or "cams.0.height_m"."""
        node: Any = self
        for part in path.split("."):
            node = node[int(part)] if isinstance(node, (list, tuple)) else getattr(node, part)
            if node is None:
                raise KeyError(path)
        return node

    def with_values(self, values: dict[str, float]) -> "RunConfig":
        """A copy with the dotted-path parameters replaced, validated again.

        Effects named here but absent are created, so "effects.bump_stop.k_N_per_m"
        works together with "effects.bump_stop.x0_m" on a run without a bump stop.
        """
        data = self.model_dump()
        for path, value in values.items():
            parts = path.split(".")
            node = data
            for part in parts[:-1]:
                key: Any = int(part) if isinstance(node, list) else part
                if isinstance(node, dict) and node.get(key) is None:
                    node[key] = {}
                node = node[key]
            node[int(parts[-1]) if isinstance(node, list) else parts[-1]] = value
        return RunConfig.model_validate(data)


# --- loading ------------------------------------------------------------------------

_UNION_TAGS = ("quarter_car", "front_fork", "swingarm", "LinearSpring", "TableSpring", "LinearDamper", "TableDamper")
"""The rig discriminator's values and the spring/damper union members, as pydantic names them in a location."""


def parse_run(text: str, file: str = "<string>") -> RunConfig:
    """Validate run-file YAML text; errors name `file`, line and field."""
    doc = YamlDoc(text, file, RunFileError)
    return doc.validate(RunConfig, doc.data, tags=_UNION_TAGS)


def load_run(path: str | Path) -> RunConfig:
    """Read and validate a YAML run file (SPEC §6)."""
    doc = YamlDoc.load(path, RunFileError)
    return doc.validate(RunConfig, doc.data, tags=_UNION_TAGS)
