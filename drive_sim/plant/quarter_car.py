"""The 2-DOF suspension on the drum and its one integrator (SPEC §5, thesis eq. 1.1–1.4).

    m1·x1'' = −F_s·∂u/∂x1
    m2·x2'' = −F_s·∂u/∂x2 + F_tire

with u the suspension travel (compression positive) and F_s the suspension force
(spring + damper + any effect terms), both pushing the masses apart. For the
`quarter_car` rig u = x2 − x1, which gives SPEC §5's equations exactly:
m1·x1'' = k1·(x2 − x1) + c1·(x2' − x1'), m2·x2'' = k1·(x1 − x2) + c1·(x1' − x2') +
k2·(w − x2) + c2·(w' − x2'). The front-fork and swingarm rigs only change u(q).

Every rig, tire and effect goes through this one kernel (classic RK4 at a fixed
step, integer-ns time), so simulation, fitting and the bench coupling cannot
quietly disagree. Effects are off unless their switch in the parameter vector is set.

Parameter vector `p` (float64), index names below; state `y`: x1, v1, x2, v2,
damper force (series-compliance state), oil temperature, and the energies
dissipated in damper, tire and friction (integrated with the motion so the energy
balance closes to the integrator's accuracy).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from drive_sim.plant.damper import damper_coefficient, damper_force
from drive_sim.plant.rigs import FORM_LEVER, RIG_QUARTER_CAR, rig_geometry, rig_jacobian
from drive_sim.plant.road import road_height, table_height
from drive_sim.plant.spring import spring_force
from drive_sim.plant.tire import TIRE_POINT, TIRE_VOLUME, lift_clip, point_tire_force, relative_cams, tire_area

# --- parameter vector layout -----------------------------------------------------
(P_RIG, P_FORM, P_M1, P_M2,
 P_SPRING_K, P_SPRING_TABLE, P_SPRING_XINIT, P_SPRING_FSTATIC,
 P_DAMP_CC, P_DAMP_CR, P_DAMP_TABLE,
 P_TIRE_MODEL, P_K2, P_C2, P_R_WHEEL, P_R_TIRE, P_K_AREA, P_APRIME, P_A_EQ, P_DELTA_EQ, P_N_EQ,
 P_LIFT, P_ROLLING,
 P_V_ROAD, P_DRUM_R, P_CIRC, P_CURVATURE, P_S_START,
 P_FC_ON, P_FC_GAIN,
 P_FRIC_FC, P_FRIC_VEPS,
 P_GAS_P0A, P_GAS_L, P_GAS_GAMMA,
 P_BS_K, P_BS_X0, P_BS_K3,
 P_COMP_ON, P_COMP_KS,
 P_FADE_ON, P_FADE_ALPHA, P_FADE_C, P_FADE_G, P_FADE_T0,
 P_BASE_ON, P_EXT_ON, P_EXT_T0, P_EXT_DT,
 P_DATA_ON, P_DATA_VEPS) = range(51)
N_DATA_TERMS = 10
"""Data-driven suspension-force terms (the discovery's sparse regression), in this order:
x, v, sign(v), x·sign(v), x·v, x², x³, |v|·v, x·|v|, |v| — x the travel [m], v its rate [m/s],
sign(v) smoothed as tanh(v/v_eps). Their coefficients sit at P_DATA_TERMS + i [N per unit]."""
P_DATA_TERMS = 51
N_HARMONICS = 3
"""Drum-angle harmonics of the road height, a_k·cos(kθ) + b_k·sin(kθ) for k = 1..3 [m]
(an eccentric drum is order 1); (a_k, b_k) sit at P_HARM + 2(k − 1), P_HARM + 2(k − 1) + 1."""
P_HARM_ON = P_DATA_TERMS + N_DATA_TERMS
P_HARM = P_HARM_ON + 1
P_ROAD_TABLE = P_HARM + 2 * N_HARMONICS
"""Set: a point tire reads the tabulated effective road `road` (`road.effective_road`) instead of the cams."""
P_SIZE = P_ROAD_TABLE + 1
EXT_W, EXT_DW, EXT_F = 0, 1, 2
"""Columns of the external-input table `ext`: base height [m], its rate [m/s], force between the masses [N]."""

# --- state ----------------------------------------------------------------------
Y_X1, Y_V1, Y_X2, Y_V2, Y_FD, Y_TEMP, Y_E_DAMP, Y_E_TIRE, Y_E_FRIC, Y_SIZE = range(10)

# --- output channels (one row per recorded step) ---------------------------------
(O_X1, O_X2, O_V1, O_V2, O_TRAVEL, O_TRAVEL_V, O_TIRE_F, O_CONTACT, O_DAMPER_F, O_SPRING_F,
 O_SUSP_F, O_ROAD, O_TIRE_FX, O_E_DAMP, O_E_TIRE, O_E_FRIC, O_TEMP, O_DAMPER_P, O_SIZE) = range(19)

GAS_MAX_FILL = 0.95
"""The gas-spring travel is capped at this fraction of its gas column L."""


@njit(cache=True, fastmath=False)
def external_inputs(t, ext, t0, dt):
    """Measured inputs at time t [s]: (base height [m], its rate [m/s], force [N]), linear between samples.

    Row i of `ext` holds the inputs at t0 + i·dt; before the first row and after the last
    the end values hold (a lead-in at rest, and no extrapolation).
    """
    x = (t - t0) / dt
    n = ext.shape[0]
    if x <= 0.0:
        return ext[0, EXT_W], 0.0, ext[0, EXT_F]
    if x >= n - 1:
        return ext[n - 1, EXT_W], 0.0, ext[n - 1, EXT_F]
    i = int(x)
    a = x - i
    return ((1.0 - a) * ext[i, EXT_W] + a * ext[i + 1, EXT_W],
            (1.0 - a) * ext[i, EXT_DW] + a * ext[i + 1, EXT_DW],
            (1.0 - a) * ext[i, EXT_F] + a * ext[i + 1, EXT_F])


@njit(cache=True, fastmath=False)
def data_force(u, du, v_eps, c):
    """Σ c_i·φ_i(u, u') [N] over the data-driven terms (DATA_TERM_NAMES), compression positive."""
    sg = math.tanh(du / v_eps)
    av = du * sg
    return (c[0] * u + c[1] * du + c[2] * sg + c[3] * u * sg + c[4] * u * du + c[5] * u * u
            + c[6] * u * u * u + c[7] * av * du + c[8] * u * av + c[9] * av)


@njit(cache=True, fastmath=False)
def road_harmonics(theta, ab):
    """Road height Σ a_k·cos(kθ) + b_k·sin(kθ) [m] and its slope d/dθ [m/rad] at drum angle θ [rad]."""
    w = 0.0
    dw = 0.0
    for k in range(ab.shape[0] // 2):
        a, b = ab[2 * k], ab[2 * k + 1]
        n = k + 1.0
        c, s = math.cos(n * theta), math.sin(n * theta)
        w += a * c + b * s
        dw += n * (b * c - a * s)
    return w, dw


@njit(cache=True, fastmath=False)
def _derivative(t, y, p, geo, cams, sxc, sfc, sxr, sfr, dv, df, sinp, cosp, ext, road_tab,
                jac, jprev, rel, scratch, dy, aux):
    """dy/dt at time t [s]; fills `aux` with the output channels of this state."""
    x1, v1, x2, v2 = y[Y_X1], y[Y_V1], y[Y_X2], y[Y_V2]
    rig = int(p[P_RIG])

    # Geometry: travel, wheel shift and frame-coupling shift, and their rates.
    rig_jacobian(rig, geo, x1, x2, jac)
    u, xw, shift = rig_geometry(rig, geo, x1, x2)
    if int(p[P_FORM]) == FORM_LEVER and rig != RIG_QUARTER_CAR:
        # The thesis's lever ratios, taken with the previous step's angles.
        u = jprev[0] * x1 + jprev[1] * x2
        du = jprev[0] * v1 + jprev[1] * v2
        ju1, ju2 = jprev[0], jprev[1]
    else:
        du = jac[0, 0] * v1 + jac[0, 1] * v2
        ju1, ju2 = jac[0, 0], jac[0, 1]
    dxw = jac[1, 0] * v1 + jac[1, 1] * v2
    if p[P_FC_ON] != 0.0:
        shift *= p[P_FC_GAIN]
        dshift = p[P_FC_GAIN] * (jac[2, 0] * v1 + jac[2, 1] * v2)
    else:
        shift = 0.0
        dshift = 0.0

    # Suspension force F_s [N], compression positive.
    f_spring = spring_force(u, du, p[P_SPRING_K], p[P_SPRING_TABLE] != 0.0, sxc, sfc, sxr, sfr,
                            p[P_SPRING_XINIT], p[P_SPRING_FSTATIC])
    fade = 1.0
    if p[P_FADE_ON] != 0.0:
        fade = max(0.0, 1.0 - p[P_FADE_ALPHA] * (y[Y_TEMP] - p[P_FADE_T0]))
    table = p[P_DAMP_TABLE] != 0.0
    f_target = fade * damper_force(du, p[P_DAMP_CC], p[P_DAMP_CR], table, dv, df)
    if p[P_COMP_ON] != 0.0:
        # Series compliance: the damper force relaxes to c·v with time constant c/k_s.
        f_damp = y[Y_FD]
        c_eff = max(fade * damper_coefficient(du, p[P_DAMP_CC], p[P_DAMP_CR], table, dv, df), 1e-9)
        dfd = (f_target - f_damp) * p[P_COMP_KS] / c_eff
        damper_power = f_damp * (du - dfd / p[P_COMP_KS])
    else:
        f_damp = f_target
        dfd = 0.0
        damper_power = f_damp * du
    f_fric = 0.0
    if p[P_FRIC_FC] != 0.0:
        f_fric = p[P_FRIC_FC] * math.tanh(du / p[P_FRIC_VEPS])
    f_gas = 0.0
    if p[P_GAS_P0A] != 0.0:
        ug = min(u, GAS_MAX_FILL * p[P_GAS_L])
        f_gas = p[P_GAS_P0A] * ((p[P_GAS_L] / (p[P_GAS_L] - ug)) ** p[P_GAS_GAMMA] - 1.0)
    f_bump = 0.0
    if p[P_BS_K] != 0.0 or p[P_BS_K3] != 0.0:
        over = u - p[P_BS_X0]
        if over > 0.0:
            f_bump = p[P_BS_K] * over + p[P_BS_K3] * over * over * over
    f_susp = f_spring + f_damp + f_fric + f_gas + f_bump
    w_base = 0.0
    dw_base = 0.0
    if p[P_EXT_ON] != 0.0:
        w_base, dw_base, f_ext = external_inputs(t, ext, p[P_EXT_T0], p[P_EXT_DT])
        f_susp += f_ext
        if p[P_BASE_ON] == 0.0:
            w_base = 0.0
            dw_base = 0.0
    if p[P_DATA_ON] != 0.0:
        f_susp += data_force(u, du, p[P_DATA_VEPS], p[P_DATA_TERMS:P_DATA_TERMS + N_DATA_TERMS])

    # Tire force [N] from equilibrium, up positive on the wheel.
    v_surface = p[P_V_ROAD]
    s_c = p[P_S_START] + v_surface * t + xw
    v_rel = v_surface + dxw
    n_eq = p[P_N_EQ]
    model = int(p[P_TIRE_MODEL])
    w_extra = w_base
    dw_extra = dw_base
    if p[P_HARM_ON] != 0.0:
        wh, whs = road_harmonics(s_c / p[P_DRUM_R], p[P_HARM:P_HARM + 2 * N_HARMONICS])
        w_extra += wh
        dw_extra += whs / p[P_DRUM_R] * v_rel
    if model == TIRE_POINT:
        if p[P_ROAD_TABLE] != 0.0:
            w, ws = table_height(s_c, road_tab, p[P_CIRC])
        else:
            w, ws = road_height(s_c, cams, p[P_CIRC])
        w += w_extra
        w_eff = w + shift
        dw_eff = ws * v_rel + dw_extra + dshift
        f_damping = p[P_C2] * (dw_eff - v2)
        f_tire = point_tire_force(w_eff, dw_eff, x2, v2, p[P_K2], p[P_C2])
        airborne = p[P_DELTA_EQ] + w_eff - x2 <= 0.0
        tilt = ws
        deflection_rate = dw_eff - v2
        road = w
    else:
        relative_cams(s_c, cams, p[P_CIRC], rel)
        h0 = p[P_DELTA_EQ] + shift + w_extra - x2
        area, darea, tilt, touching = tire_area(h0, dshift + dw_extra - v2, v_rel, rel, p[P_DRUM_R],
                                                p[P_CURVATURE] != 0.0, p[P_R_WHEEL], p[P_R_TIRE],
                                                sinp, cosp, model == TIRE_VOLUME, scratch)
        c_area = p[P_C2] / p[P_APRIME]
        f_damping = c_area * darea
        f_tire = p[P_K_AREA] * (area - p[P_A_EQ]) + f_damping
        airborne = touching == 0
        deflection_rate = darea / p[P_APRIME]
        road, _ = road_height(s_c, cams, p[P_CIRC])
        road += w_extra
    clipped = False
    if p[P_LIFT] != 0.0:
        clipped = airborne or f_tire < -n_eq
        f_tire = lift_clip(f_tire, airborne, n_eq)
    tire_power = 0.0 if clipped else f_damping * deflection_rate

    dy[Y_X1] = v1
    dy[Y_V1] = -f_susp * ju1 / p[P_M1]
    dy[Y_X2] = v2
    dy[Y_V2] = (-f_susp * ju2 + f_tire) / p[P_M2]
    dy[Y_FD] = dfd
    dy[Y_TEMP] = 0.0
    if p[P_FADE_ON] != 0.0:
        dy[Y_TEMP] = (damper_power - p[P_FADE_G] * (y[Y_TEMP] - p[P_FADE_T0])) / p[P_FADE_C]
    dy[Y_E_DAMP] = damper_power
    dy[Y_E_TIRE] = tire_power
    dy[Y_E_FRIC] = f_fric * du

    aux[O_X1], aux[O_X2], aux[O_V1], aux[O_V2] = x1, x2, v1, v2
    aux[O_TRAVEL], aux[O_TRAVEL_V] = u, du
    aux[O_TIRE_F] = f_tire
    aux[O_CONTACT] = 0.0 if airborne else 1.0
    aux[O_DAMPER_F], aux[O_SPRING_F], aux[O_SUSP_F] = f_damp, f_spring, f_susp
    aux[O_ROAD] = road
    # Longitudinal force on the drum surface, against its motion: the tilted normal
    # force plus rolling resistance (zero load while airborne).
    normal = n_eq + f_tire
    aux[O_TIRE_FX] = normal * tilt + p[P_ROLLING] * normal
    aux[O_E_DAMP], aux[O_E_TIRE], aux[O_E_FRIC] = y[Y_E_DAMP], y[Y_E_TIRE], y[Y_E_FRIC]
    aux[O_TEMP] = y[Y_TEMP]
    aux[O_DAMPER_P] = damper_power


@njit(cache=True, fastmath=False)
def integrate(y, p, geo, cams, sxc, sfc, sxr, sfr, dv, df, sinp, cosp, ext, road_tab, jprev,
              step0, n_steps, dt_ns, every, out):
    """Advance state `y` in place by `n_steps` RK4 steps of `dt_ns` [ns] from step index `step0`.

    Row j of `out` receives the channels at step step0 + j·every (before stepping);
    returns the number of rows written. `jprev` carries the lever ratios between calls.
    """
    dt = dt_ns * 1e-9
    n = y.shape[0]
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    tmp = np.empty(n)
    aux = np.empty(O_SIZE)
    jac = np.empty((3, 2))
    rel = np.empty((cams.shape[0], 3))
    scratch = np.zeros((3, sinp.shape[0]))
    rows = 0
    for k in range(n_steps):
        step = step0 + k
        t = step * dt_ns * 1e-9
        _derivative(t, y, p, geo, cams, sxc, sfc, sxr, sfr, dv, df, sinp, cosp, ext, road_tab,
                    jac, jprev, rel, scratch, k1, aux)
        if k % every == 0 and rows < out.shape[0]:
            out[rows, :] = aux
            rows += 1
        for i in range(n):
            tmp[i] = y[i] + 0.5 * dt * k1[i]
        _derivative(t + 0.5 * dt, tmp, p, geo, cams, sxc, sfc, sxr, sfr, dv, df, sinp, cosp, ext, road_tab,
                    jac, jprev, rel, scratch, k2, aux)
        for i in range(n):
            tmp[i] = y[i] + 0.5 * dt * k2[i]
        _derivative(t + 0.5 * dt, tmp, p, geo, cams, sxc, sfc, sxr, sfr, dv, df, sinp, cosp, ext, road_tab,
                    jac, jprev, rel, scratch, k3, aux)
        for i in range(n):
            tmp[i] = y[i] + dt * k3[i]
        _derivative(t + dt, tmp, p, geo, cams, sxc, sfc, sxr, sfr, dv, df, sinp, cosp, ext, road_tab,
                    jac, jprev, rel, scratch, k4, aux)
        for i in range(n):
            y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        if int(p[P_RIG]) != RIG_QUARTER_CAR:
            rig_jacobian(int(p[P_RIG]), geo, y[Y_X1], y[Y_X2], jac)
            jprev[0], jprev[1] = jac[0, 0], jac[0, 1]
    return rows
