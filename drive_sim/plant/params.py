"""From a validated run (and the effects asked for) to the kernel's arrays.

This is the one place where names become indices: `Packed.named()` turns the
parameter vector back into names and SI values for the result's `params`.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from drive_sim.plant import quarter_car as qc
from drive_sim.plant.config import DATA_TERM_NAMES, Drum, Effects, RunConfig, TableDamper, TableSpring
from drive_sim.plant.rigs import FORM_EXACT, FORM_LEVER, pack_geometry, rig_jacobian
from drive_sim.plant.road import effective_road, pack_cams
from drive_sim.plant.spring import interp_linear_extrap
from drive_sim.plant.tire import TIRE_AREA, TIRE_POINT, TIRE_VOLUME, ray_angles, tire_area

KMH = 1.0 / 3.6
EQUILIBRIUM_PROBE_M = 1e-6
"""Deflection step [m] for the area tire's slope dA/dδ at equilibrium."""

_TIRE_CODES = {"point": TIRE_POINT, "area": TIRE_AREA, "volume": TIRE_VOLUME}
_NAMES = {v: k[2:].lower() for k, v in vars(qc).items() if k.startswith("P_") and k != "P_SIZE"}
_NAMES.update({qc.P_DATA_TERMS + i: f"data[{n}]" for i, n in enumerate(DATA_TERM_NAMES)})
_NAMES.update({qc.P_HARM + i: f"harmonic[{i}]" for i in range(2 * qc.N_HARMONICS)})


@dataclass(frozen=True)
class Packed:
    """Everything `quarter_car.integrate` needs besides the state and the output buffer."""

    p: np.ndarray
    geo: np.ndarray
    cams: np.ndarray
    spring_tables: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    damper_table: tuple[np.ndarray, np.ndarray]
    sin_phi: np.ndarray
    cos_phi: np.ndarray
    effects: Effects
    sensor_lag_s: float
    ext: np.ndarray = field(default_factory=lambda: np.zeros((1, 3)))
    """Measured inputs (base height, its rate, force) per row; see `with_inputs`."""
    road: np.ndarray = field(default_factory=lambda: np.zeros((2, 2)))
    """The effective road (height, slope) over one circumference, when a ring tire wraps the cams."""

    def args(self) -> tuple:
        return (self.p, self.geo, self.cams, *self.spring_tables, *self.damper_table,
                self.sin_phi, self.cos_phi, self.ext, self.road)

    def with_inputs(self, ext: np.ndarray, t0_s: float, dt_s: float) -> "Packed":
        """These arrays with measured inputs: row i of `ext` (base m, base rate m/s, force N) at t0 + i·dt [s]."""
        p = self.p.copy()
        p[qc.P_EXT_ON] = 1.0
        p[qc.P_EXT_T0], p[qc.P_EXT_DT] = t0_s, dt_s
        return replace(self, p=p, ext=np.ascontiguousarray(ext, dtype=float))

    def named(self) -> dict[str, float]:
        return {_NAMES[i]: float(v) for i, v in enumerate(self.p)}


def _equilibrium_area(p: np.ndarray, sin_phi, cos_phi, volume: bool, h0: float) -> float:
    empty = np.zeros((0, 3))
    scratch = np.zeros((3, sin_phi.shape[0]))
    area, _, _, _ = tire_area(h0, 0.0, 0.0, empty, p[qc.P_DRUM_R], p[qc.P_CURVATURE] != 0.0,
                              p[qc.P_R_WHEEL], p[qc.P_R_TIRE], sin_phi, cos_phi, volume, scratch)
    return area


def pack(run: RunConfig, effects: Effects | None = None, speed_kmh: float | None = None,
         start_angle_rad: float = 0.0) -> Packed:
    """Build the kernel's parameter vector and tables for `run` with `effects` on top of its own."""
    eff = run.effects.merged(effects)
    rig, tire = run.rig, run.rig.tire
    drum = run.drum if run.drum is not None else Drum(speed_kmh=0.0)
    p = np.zeros(qc.P_SIZE)
    rig_code, geo = pack_geometry(rig)
    p[qc.P_RIG] = rig_code
    p[qc.P_FORM] = FORM_LEVER if getattr(rig, "formulation", "exact") == "lever" else FORM_EXACT
    p[qc.P_M1], p[qc.P_M2] = rig.m1_kg, rig.m2_kg

    empty = np.zeros(2)
    spring_tables = (empty, empty, empty, empty)
    if isinstance(rig.spring, TableSpring):
        s = rig.spring
        spring_tables = tuple(np.asarray(a, dtype=float) for a in (
            s.compression_travel_m, s.compression_force_N, s.rebound_travel_m, s.rebound_force_N))
        p[qc.P_SPRING_TABLE] = 1.0
        p[qc.P_SPRING_XINIT] = s.initial_compression_m
        p[qc.P_SPRING_FSTATIC] = interp_linear_extrap(s.initial_compression_m, spring_tables[0],
                                                      spring_tables[1])
    else:
        p[qc.P_SPRING_K] = rig.spring.k_N_per_m

    damper_table = (np.zeros(3), np.zeros(3))
    if isinstance(rig.damper, TableDamper):
        damper_table = (np.asarray(rig.damper.velocity_m_per_s, dtype=float),
                        np.asarray(rig.damper.force_N, dtype=float))
        p[qc.P_DAMP_TABLE] = 1.0
    else:
        p[qc.P_DAMP_CC] = rig.damper.c_compression_Ns_per_m
        p[qc.P_DAMP_CR] = rig.damper.c_rebound_Ns_per_m

    model = tire.model
    k_area = tire.k_area_N_per_m2 if model == "area" else tire.k_volume_N_per_m3
    ring = eff.tire_enveloping is not None and eff.tire_enveloping.model == "ring"
    if eff.tire_enveloping is not None and not ring:
        model = eff.tire_enveloping.model
        k_area = eff.tire_enveloping.k_area_N_per_m2 or None
    p[qc.P_TIRE_MODEL] = _TIRE_CODES[model]
    p[qc.P_K2] = tire.k_N_per_m
    p[qc.P_C2] = eff.tire_damping.c_Ns_per_m if eff.tire_damping is not None else tire.c_Ns_per_m
    p[qc.P_R_WHEEL], p[qc.P_R_TIRE] = tire.radius_m, tire.r_tire
    if eff.tire_enveloping is not None and eff.tire_enveloping.section_radius_m is not None:
        p[qc.P_R_TIRE] = min(eff.tire_enveloping.section_radius_m, 0.95 * tire.radius_m)
    n_eq = rig.static_tire_load_N()
    p[qc.P_N_EQ] = n_eq
    p[qc.P_DELTA_EQ] = n_eq / tire.k_N_per_m  # eq. 1.17: the road is raised by this
    p[qc.P_LIFT] = float(tire.lift or eff.wheel_lift is not None)
    p[qc.P_ROLLING] = tire.rolling_resistance

    factor = eff.speed_error.factor if eff.speed_error is not None else 1.0
    speed = drum.speed_kmh if speed_kmh is None else speed_kmh
    p[qc.P_V_ROAD] = speed * KMH * factor
    p[qc.P_DRUM_R] = drum.radius_m
    p[qc.P_CIRC] = 2.0 * np.pi * drum.radius_m
    p[qc.P_CURVATURE] = float(drum.curvature)
    p[qc.P_S_START] = start_angle_rad * drum.radius_m

    phi = ray_angles(tire.rays)
    sin_phi, cos_phi = np.sin(phi), np.cos(phi)
    if model != "point":
        volume = model == "volume"
        d_eq = p[qc.P_DELTA_EQ]
        p[qc.P_A_EQ] = _equilibrium_area(p, sin_phi, cos_phi, volume, d_eq)
        h = EQUILIBRIUM_PROBE_M
        p[qc.P_APRIME] = (_equilibrium_area(p, sin_phi, cos_phi, volume, d_eq + h)
                          - _equilibrium_area(p, sin_phi, cos_phi, volume, d_eq - h)) / (2 * h)
        # Left out, the area stiffness is the one that matches k2 at equilibrium.
        p[qc.P_K_AREA] = k_area if k_area else tire.k_N_per_m / p[qc.P_APRIME]
    else:
        p[qc.P_APRIME] = 1.0

    fc_gain = 1.0 if tire.frame_coupling else 0.0
    if eff.frame_coupling is not None:
        fc_gain = eff.frame_coupling.gain
    p[qc.P_FC_ON] = float(fc_gain != 0.0)
    p[qc.P_FC_GAIN] = fc_gain
    if eff.coulomb_friction is not None:
        p[qc.P_FRIC_FC] = eff.coulomb_friction.F_c_N
        p[qc.P_FRIC_VEPS] = eff.coulomb_friction.v_eps_m_per_s
    if eff.gas_spring is not None:
        p[qc.P_GAS_P0A] = eff.gas_spring.p0A_N
        p[qc.P_GAS_L] = eff.gas_spring.L_m
        p[qc.P_GAS_GAMMA] = eff.gas_spring.gamma
    if eff.bump_stop is not None:
        p[qc.P_BS_K] = eff.bump_stop.k_N_per_m
        p[qc.P_BS_X0] = eff.bump_stop.x0_m
        p[qc.P_BS_K3] = eff.bump_stop.k3_N_per_m3
    if eff.damper_compliance is not None:
        p[qc.P_COMP_ON] = 1.0
        p[qc.P_COMP_KS] = eff.damper_compliance.k_s_N_per_m
    fade = eff.temperature_fade
    p[qc.P_FADE_T0] = fade.T0_C if fade is not None else 20.0
    if fade is not None:
        p[qc.P_FADE_ON] = 1.0
        p[qc.P_FADE_ALPHA] = fade.alpha_per_K
        p[qc.P_FADE_C] = fade.C_J_per_K
        p[qc.P_FADE_G] = fade.G_W_per_K

    p[qc.P_BASE_ON] = float(run.base is not None)
    p[qc.P_DATA_VEPS] = 0.005
    if eff.data_terms is not None and eff.data_terms.terms:
        p[qc.P_DATA_ON] = 1.0
        p[qc.P_DATA_VEPS] = eff.data_terms.v_eps_m_per_s
        for name, c in eff.data_terms.terms.items():
            p[qc.P_DATA_TERMS + DATA_TERM_NAMES.index(name)] = c
    if eff.road_harmonics is not None:
        h = eff.road_harmonics
        p[qc.P_HARM_ON] = 1.0
        p[qc.P_HARM:qc.P_HARM + 6] = h.c1_m, h.s1_m, h.c2_m, h.s2_m, h.c3_m, h.s3_m

    cams = pack_cams(run.cams)
    road = np.zeros((2, 2))
    if ring:
        if model != "point":
            raise ValueError("effects.tire_enveloping.model 'ring' needs a point tire (rig.tire.model: point)")
        road = effective_road(cams, p[qc.P_CIRC], eff.tire_enveloping.ring_radius_m, eff.tire_enveloping.footprint_m)
        p[qc.P_ROAD_TABLE] = 1.0

    return Packed(p=p, geo=geo, cams=cams, spring_tables=spring_tables,
                  damper_table=damper_table, sin_phi=sin_phi, cos_phi=cos_phi, effects=eff,
                  sensor_lag_s=eff.sensor_lag.tau_s if eff.sensor_lag is not None else 0.0, road=road)


def initial_state(packed: Packed, x1: float = 0.0, v1: float = 0.0, x2: float = 0.0,
                  v2: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(y, jprev): the state vector at (x1, v1, x2, v2) and the lever ratios there."""
    y = np.zeros(qc.Y_SIZE)
    y[qc.Y_X1], y[qc.Y_V1], y[qc.Y_X2], y[qc.Y_V2] = x1, v1, x2, v2
    y[qc.Y_TEMP] = packed.p[qc.P_FADE_T0]
    jac = np.zeros((3, 2))
    rig_jacobian(int(packed.p[qc.P_RIG]), packed.geo, x1, x2, jac)
    return y, jac[0].copy()
