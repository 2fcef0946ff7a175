"""Rig geometry (thesis §2.2): from mass displacements to suspension travel.

Each rig maps the generalised coordinates q = (x1, x2) to
- u: suspension travel [m], compression positive (spring/damper length change),
- xw: horizontal displacement of the wheel centre [m] (moves the contact on the drum),
- shift: the frame-coupling road shift of eq. 1.25 [m] (used only when enabled).
x1 is the sprung mass's displacement along its arc [m] (the quarter car: vertical),
x2 the wheel centre's vertical displacement [m]; both zero at static equilibrium.
Forces go back to the masses by virtual work: Q = −F_s·∂u/∂q.

Our planar reading of the thesis's figures 5–9 (the figures themselves are lost):
- front_fork: the beam turns about the pivot (origin) by α = α0 + x1/l2; the fork's
  top mount sits at radius l1 on the beam; the fork is rigid with the beam, so its
  angle to the vertical is γ = γ0 + (α − α0); the wheel centre slides along the fork
  axis, u = l3 − (A_y − y_C)/cos γ.
- swingarm: the frame turns about the pivot (origin) by Δα = x1/l2, carrying the
  swingarm pivot a and the upper shock mount s; the swingarm (a→b→c, rigid) turns
  so that the wheel centre c sits at height c0_y + x2; u = |s − b|₀ − |s − b|.
The thesis's own formulation ("lever") uses the ratios ∂u/∂q evaluated with the
previous step's angles: u = J(q_prev)·q.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

RIG_QUARTER_CAR, RIG_FRONT_FORK, RIG_SWINGARM = 0, 1, 2
FORM_EXACT, FORM_LEVER = 0, 1
JACOBIAN_STEP_M = 1e-7
"""Central-difference step [m] for ∂(u, xw, shift)/∂q of the rigs."""

# Geometry array layout (front fork)
F_L1, F_L2, F_L3, F_ALPHA0, F_GAMMA0 = 0, 1, 2, 3, 4
# Geometry array layout (swingarm): l2, then rest hardpoints a, b, c, s as x, y pairs
S_L2, S_AX, S_AY, S_BX, S_BY, S_CX, S_CY, S_SX, S_SY = 0, 1, 2, 3, 4, 5, 6, 7, 8
GEOMETRY_SIZE = 9


@njit(cache=True, fastmath=False)
def front_fork_geometry(g, x1, x2):
    """Front fork on the rotating beam: (u, xw, shift) [m] at (x1, x2) [m] (thesis §2.2.1, eq. 1.25)."""
    l1, l2, l3, a0, g0 = g[F_L1], g[F_L2], g[F_L3], g[F_ALPHA0], g[F_GAMMA0]
    alpha = a0 + x1 / l2
    gamma = g0 + (alpha - a0)
    ax, ay = l1 * math.cos(alpha), l1 * math.sin(alpha)
    cx0 = l1 * math.cos(a0) + l3 * math.sin(g0)
    cy0 = l1 * math.sin(a0) - l3 * math.cos(g0)
    length = (ay - (cy0 + x2)) / math.cos(gamma)
    u = l3 - length
    xw = ax + length * math.sin(gamma) - cx0
    shift = (l1 + l2) * (math.sin(a0) - math.sin(alpha))
    return u, xw, shift


@njit(cache=True, fastmath=False)
def _rotate(x, y, angle):
    c, s = math.cos(angle), math.sin(angle)
    return c * x - s * y, s * x + c * y


@njit(cache=True, fastmath=False)
def swingarm_geometry(g, x1, x2):
    """Swingarm with coilover: (u, xw, shift) [m] at (x1, x2) [m] (thesis §2.2.2, eq. 1.7–1.15)."""
    d_alpha = x1 / g[S_L2]
    ax, ay = _rotate(g[S_AX], g[S_AY], d_alpha)
    sx, sy = _rotate(g[S_SX], g[S_SY], d_alpha)
    rcx, rcy = g[S_CX] - g[S_AX], g[S_CY] - g[S_AY]
    rbx, rby = g[S_BX] - g[S_AX], g[S_BY] - g[S_AY]
    rc = math.hypot(rcx, rcy)
    phi_c = math.atan2(rcy, rcx)
    # The swingarm turns by β so that the wheel centre sits at c0_y + x2 (eq. 1.7).
    sin_arg = (g[S_CY] + x2 - ay) / rc
    sin_arg = min(1.0, max(-1.0, sin_arg))
    beta = math.asin(sin_arg) - phi_c
    bx, by = _rotate(rbx, rby, beta)
    cx, cy = _rotate(rcx, rcy, beta)
    length = math.hypot(sx - (ax + bx), sy - (ay + by))
    length0 = math.hypot(g[S_SX] - g[S_BX], g[S_SY] - g[S_BY])
    u = length0 - length
    xw = ax + cx - g[S_CX]
    r_wheel = math.hypot(g[S_CX], g[S_CY])
    a_wheel = math.atan2(g[S_CY], g[S_CX])
    shift = r_wheel * (math.sin(a_wheel) - math.sin(a_wheel + d_alpha))
    return u, xw, shift


@njit(cache=True, fastmath=False)
def rig_geometry(rig, g, x1, x2):
    """(u, xw, shift) [m] of any rig; the quarter car: u = x2 − x1, xw = 0, shift = −x1."""
    if rig == RIG_FRONT_FORK:
        return front_fork_geometry(g, x1, x2)
    if rig == RIG_SWINGARM:
        return swingarm_geometry(g, x1, x2)
    return x2 - x1, 0.0, -x1


@njit(cache=True, fastmath=False)
def rig_jacobian(rig, g, x1, x2, jac):
    """Fill jac (3, 2) with ∂(u, xw, shift)/∂(x1, x2) (central differences; exact for the quarter car)."""
    if rig == RIG_QUARTER_CAR:
        jac[0, 0], jac[0, 1] = -1.0, 1.0
        jac[1, 0], jac[1, 1] = 0.0, 0.0
        jac[2, 0], jac[2, 1] = -1.0, 0.0
        return
    h = JACOBIAN_STEP_M
    for j in range(2):
        d1 = h if j == 0 else 0.0
        d2 = h if j == 1 else 0.0
        up, xp, sp = rig_geometry(rig, g, x1 + d1, x2 + d2)
        um, xm, sm = rig_geometry(rig, g, x1 - d1, x2 - d2)
        jac[0, j] = (up - um) / (2.0 * h)
        jac[1, j] = (xp - xm) / (2.0 * h)
        jac[2, j] = (sp - sm) / (2.0 * h)


def pack_geometry(rig) -> tuple[int, np.ndarray]:
    """Rig config -> (rig code, geometry array)."""
    g = np.zeros(GEOMETRY_SIZE)
    if rig.type == "front_fork":
        g[[F_L1, F_L2, F_L3]] = rig.l1_m, rig.l2_m, rig.l3_m
        g[F_ALPHA0], g[F_GAMMA0] = math.radians(rig.alpha0_deg), math.radians(rig.gamma0_deg)
        return RIG_FRONT_FORK, g
    if rig.type == "swingarm":
        g[S_L2] = rig.l2_m
        g[[S_AX, S_AY]], g[[S_BX, S_BY]] = rig.a_m, rig.b_m
        g[[S_CX, S_CY]], g[[S_SX, S_SY]] = rig.c_m, rig.s_m
        return RIG_SWINGARM, g
    return RIG_QUARTER_CAR, g
