"""The library of candidate effects (SPEC §6 ids): what each adds to the model, its parameters and bounds.

Each effect is switched on through the run file's own `effects` block (the plant's
`quarter_car` kernel implements every term; `drive_sim.plant.config.Effects`), so
the discovery never integrates anything itself: a candidate is the run with
`run.with_values({...})` applied, simulated by the plant.

Parameters are named by their dotted path in the run file, have SI units and
bounds; some bounds depend on the run (a tire damping relative to the rig's, a
bump-stop onset inside the measured travel), so `Effect.form_space(obs)` returns
the concrete search space. Constants an effect needs but that one recording cannot
separate from its main parameter (a gas chamber length, the oil's heat capacity)
are fixed here and named in the report.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Param:
    path: str
    """Dotted path in the run file, e.g. 'effects.coulomb_friction.F_c_N'."""
    unit: str
    lo: float
    hi: float
    init: float
    log: bool = False
    """Search in log space (stiffnesses spanning decades)."""
    nested: bool = False
    """The lower bound switches a part of the effect off: ending there is a simpler form of the
    same effect, not a sign that the effect wants to be another."""

    @property
    def name(self) -> str:
        return self.path.split(".")[-1]


@dataclass(frozen=True)
class Observed:
    """What the measurement says about scales, for run-relative bounds."""

    travel_max_m: float
    tire_c_Ns_per_m: float
    spring_k_N_per_m: float
    damper_c_Ns_per_m: float
    static_load_N: float
    speed_factor: float = 1.0
    """drum speed over nominal, estimated from the recording's own periodicity"""
    tire_radius_m: float = 0.3


@dataclass(frozen=True)
class Effect:
    id: str
    meaning: str
    equation: str
    space: Callable[[Observed], tuple[dict[str, float], tuple[Param, ...]]]
    """obs -> (fixed values set when the effect is on, free parameters)."""
    signals: tuple[str, ...] = field(default=())
    """Residual signatures that point at this effect (for the report's reasoning)."""
    expand: Callable[[dict, object], dict] | None = None
    """Maps parameters that are not run-file paths (e.g. 'damper_scale') onto run-file paths."""
    forms: dict[str, Callable[[Observed], tuple[dict[str, float], tuple[Param, ...]]]] = field(default_factory=dict)
    """Other forms of the same effect (name -> space). Each is fitted as well; the better stands
    for the effect (a generic road filter, and the thesis's own ray tire)."""

    def form_space(self, obs: Observed, form: str | None = None):
        """The search space of the default form (`space`) or of a named other form."""
        return self.space(obs) if form is None else self.forms[form](obs)


GAS_CHAMBER_L_M = 0.15
"""Gas/air chamber length [m] assumed for `gas_spring` (one run cannot separate it from p0·A)."""
OIL_HEAT_CAPACITY_J_PER_K = 60.0
"""Damper heat capacity [J/K] assumed for `temperature_fade` (with cooling 0.5 W/K)."""
OIL_COOLING_W_PER_K = 0.5


def _tire_enveloping(o: Observed):
    # A generic road filter, not one carcass model: a rigid ring of fitted radius (how far ahead a
    # bump is felt, how its top is rounded) and a footprint of fitted length (how the contact patch
    # averages the profile). Real tires, the thesis's ray tire and elliptical-cam models all envelop
    # in their own way; between them these two lengths follow each.
    r = o.tire_radius_m
    return {"effects.tire_enveloping.model": "ring"}, (
        Param("effects.tire_enveloping.ring_radius_m", "m", 0.02 * r, 2.0 * r, 0.5 * r, log=True, nested=True),
        Param("effects.tire_enveloping.footprint_m", "m", 0.0, 0.8 * r, 0.1 * r, nested=True))


def _ray_tire(o: Observed):
    # the thesis's 180-ray area tire as the run file's tire describes it (its stiffness from k2):
    # nothing to fit, the ring form above is the one with free lengths
    return {"effects.tire_enveloping.model": "area"}, ()


def _frame_coupling(o: Observed):
    return {}, (Param("effects.frame_coupling.gain", "-", 0.0, 2.0, 0.5),)


def _wheel_lift(o: Observed):
    return {"effects.wheel_lift": {}}, ()


def _tire_damping(o: Observed):
    hi = max(20.0 * o.tire_c_Ns_per_m, 2000.0)
    return {}, (Param("effects.tire_damping.c_Ns_per_m", "N·s/m", 0.0, hi, max(2.0 * o.tire_c_Ns_per_m, 100.0)),)


def _coulomb(o: Observed):
    return {}, (Param("effects.coulomb_friction.F_c_N", "N", 0.0, 0.5 * o.static_load_N, 0.05 * o.static_load_N),)


def _gas(o: Observed):
    fixed = {"effects.gas_spring.L_m": GAS_CHAMBER_L_M, "effects.gas_spring.gamma": 1.4}
    # p0·A of a progression that at most triples the spring over the travel
    hi = 3.0 * o.spring_k_N_per_m * GAS_CHAMBER_L_M / 1.4
    return fixed, (Param("effects.gas_spring.p0A_N", "N", 0.0, hi, 0.1 * hi),)


def _bump_stop(o: Observed):
    span = max(o.travel_max_m, 1e-3)
    return {"effects.bump_stop.k3_N_per_m3": 0.0}, (
        Param("effects.bump_stop.k_N_per_m", "N/m", 0.05 * o.spring_k_N_per_m, 50.0 * o.spring_k_N_per_m,
              2.0 * o.spring_k_N_per_m, log=True),
        Param("effects.bump_stop.x0_m", "m", 0.2 * span, 1.2 * span, 0.7 * span),
    )


def _compliance(o: Observed):
    c = o.damper_c_Ns_per_m
    # series stiffness giving lag times c/k_s from 1 ms (below that a lag hides between 1 kHz samples)
    # to 50 ms
    return {}, (Param("effects.damper_compliance.k_s_N_per_m", "N/m", c / 0.05, c / 1e-3, c / 0.005, log=True),)


def _fade(o: Observed):
    fixed = {"effects.temperature_fade.C_J_per_K": OIL_HEAT_CAPACITY_J_PER_K,
             "effects.temperature_fade.G_W_per_K": OIL_COOLING_W_PER_K,
             "effects.temperature_fade.T0_C": 20.0}
    # The oil has warmed for an unknown time before the recording starts: the damping at its
    # start is a second parameter (damper_scale = 1 − α·ΔT_start), the fade rate the first.
    return fixed, (Param("effects.temperature_fade.alpha_per_K", "1/K", 0.0, 0.2, 0.01),
                   Param("damper_scale", "-", 0.3, 1.3, 1.0))


def _scale_damper(values: dict, run) -> dict:
    """'damper_scale' -> the run's damper coefficients (or table forces) times that factor."""
    values = dict(values)
    s = values.pop("damper_scale", None)
    if s is None:
        return values
    d = run.rig.damper
    if hasattr(d, "c_compression_Ns_per_m"):
        values["rig.damper.c_compression_Ns_per_m"] = s * d.c_compression_Ns_per_m
        values["rig.damper.c_rebound_Ns_per_m"] = s * d.c_rebound_Ns_per_m
    else:
        values["rig.damper.force_N"] = [s * f for f in d.force_N]
    return values


def _speed(o: Observed):
    return {}, (Param("effects.speed_error.factor", "-", 0.9, 1.1, min(max(o.speed_factor, 0.901), 1.099)),)


def _sensor_lag(o: Observed):
    return {}, (Param("effects.sensor_lag.tau_s", "s", 0.0, 0.05, 0.005),)


LIBRARY: dict[str, Effect] = {e.id: e for e in (
    Effect("tire_enveloping", "the tire wraps the bump: contact starts before the bump reaches the wheel centre",
           "point tire on the effective road of a rigid ring (radius ρ) with a Hann footprint (length ℓ); "
           "or the 180-ray area tire (thesis §2.5)", _tire_enveloping,
           ("residual leads the bump", "early rise"), forms={"area": _ray_tire}),
    Effect("frame_coupling", "sprung-mass rotation shifts the road seen by the tire (eq. 1.25)",
           "w_tire = w − gain·x1", _frame_coupling, ("correlates with sprung position",)),
    Effect("wheel_lift", "tire force cannot go below −N_eq (no pulling)",
           "F_tire = max(F_tire, −N_eq)", _wheel_lift, ("residual where the tire would pull",)),
    Effect("tire_damping", "tire damping differs from the model's", "c2 replaced", _tire_damping,
           ("ringing after the bump",)),
    Effect("coulomb_friction", "seal/bushing friction, force ∝ sign of travel velocity",
           "F += F_c·tanh(v/v_eps)", _coulomb, ("correlates with velocity sign",)),
    Effect("gas_spring", "position-dependent force beyond the linear spring (gas charge, air progression)",
           "F += p0A·((L/(L − u))^γ − 1)", _gas, ("grows with travel",)),
    Effect("bump_stop", "extra stiffness near the end of travel", "F += k·(u − x0) for u > x0", _bump_stop,
           ("at peak compression",)),
    Effect("damper_compliance", "damper force lags velocity near reversal (series compliance)",
           "dF/dt = k_s·(v − F/c)", _compliance, ("near velocity reversals",)),
    Effect("temperature_fade", "damping falls as the oil warms", "c·(1 − α·(T − T0)), C·dT/dt = F·v − G·(T − T0)",
           _fade, ("grows with time",), expand=_scale_damper),
    Effect("speed_error", "the drum turns at a different speed than nominal", "v_drum·factor", _speed,
           ("drifts in drum phase",)),
    Effect("sensor_lag", "the sensor or its filter delays the signal", "first-order lag τ on the measured signal",
           _sensor_lag, ("residual ∝ derivative",)),
)}
