"""The tire (thesis §2.5–2.6): point contact, the 180-ray area model, its volume variant.

All heights are in the tire's local frame (origin at the unloaded wheel's bottom
point, y up); the flat road is raised by the static deflection δ_eq = N_eq/k2 so
that a run starts in equilibrium, and the equilibrium area is subtracted from the
area, so forces are measured from equilibrium (SPEC §5).

Ray model. Ray i leaves the wheel centre at angle φ_i from straight down (the 180
ray centres −89.5°, −88.5°, … +89.5°: 1° apart, never exactly horizontal). Along
it the road lies at distance l_TC, found from r_wheel − l·cos φ = h(l·sin φ)
(eq. 1.20–1.22). The radial compression is ΔT = r_wheel − l_TC (eq. 1.16), clipped
to [0, r_tire]. Instead of summing ΔT·Δφ ray by ray, which makes the stiffness
jump each time one more ray touches the road (the stair-step), ΔT is taken as
piecewise linear in φ between rays and integrated exactly, with the edge of the
contact located where the linear interpolant crosses zero. The area is
A = r_mid·∫ΔT dφ with r_mid = (2·r_wheel − r_tire)/2, the thesis's scale factor
(2r_wheel − r_tire)·π/(2·180) per degree.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from drive_sim.plant.road import drum_drop

TIRE_POINT, TIRE_AREA, TIRE_VOLUME = 0, 1, 2
MIN_RAY_SLOPE = 1e-3
"""Floor of |cos φ + h_x·sin φ| in the compression rate: a ray grazing the road."""


def ray_angles(n: int = 180) -> np.ndarray:
    """Ray centre angles φ [rad] from −90° to +90°, n of them, equally spaced."""
    return np.radians(-90.0 + (np.arange(n) + 0.5) * 180.0 / n)


@njit(cache=True, fastmath=False)
def point_tire_force(w, dw, x2, v2, k2, c2):
    """Point contact (eq. 1.2's tire term) [N]: k2·(w − x2) + c2·(w' − x2'); it may pull."""
    return k2 * (w - x2) + c2 * (dw - v2)


@njit(cache=True, fastmath=False)
def lift_clip(force, airborne, n_eq):
    """Wheel lift (thesis §2.6) [N]: never below −N_eq, and exactly −N_eq while airborne."""
    if airborne or force < -n_eq:
        return -n_eq
    return force


@njit(cache=True, fastmath=False)
def segment_area(dt, r_t):
    """Compressed circular segment of the tire cross-section (eq. 1.23–1.24) [m²].

    θ = acos((r_t − ΔT)/r_t); A = r_t²·θ − r_t·sin θ·r_t·cos θ. Returns (A, dA/dΔT).
    """
    c = (r_t - dt) / r_t
    c = min(1.0, max(-1.0, c))
    th = math.acos(c)
    s = math.sin(th)
    return r_t * r_t * (th - s * c), 2.0 * r_t * s


@njit(cache=True, fastmath=False)
def relative_cams(s_c, cams, circ, rel):
    """Cams seen from the wheel centre: rows (x_start, length, height), x ahead of the centre [m].

    The start is wrapped to [−C/2, C/2) so the ray loop needs no modulo.
    """
    for i in range(cams.shape[0]):
        x = (cams[i, 0] - s_c) % circ
        if x >= 0.5 * circ:
            x -= circ
        rel[i, 0] = x
        rel[i, 1] = cams[i, 1]
        rel[i, 2] = cams[i, 2]


@njit(cache=True, fastmath=False)
def _road_rel(x, h0, rel, drum_r, curvature):
    """Road height h(x) [m] in the local frame, its slope dh/dx and the cams' slope dw/ds."""
    w = 0.0
    dw = 0.0
    for i in range(rel.shape[0]):
        d = x - rel[i, 0]
        length = rel[i, 1]
        if 0.0 <= d < length:
            k = 2.0 * math.pi / length
            w += 0.5 * rel[i, 2] * (1.0 - math.cos(k * d))
            dw += 0.5 * rel[i, 2] * k * math.sin(k * d)
    h = h0 + w
    hx = dw
    if curvature:
        h -= drum_drop(x, drum_r)
        if abs(x) < drum_r:
            hx -= x / math.sqrt(drum_r * drum_r - x * x)
    return h, hx, dw


@njit(cache=True, fastmath=False)
def _ray_meets_cam(sp, l_cap, rel):
    x_lo = min(0.0, sp * l_cap)
    x_hi = max(0.0, sp * l_cap)
    for i in range(rel.shape[0]):
        if rel[i, 0] <= x_hi and rel[i, 0] + rel[i, 1] >= x_lo:
            return True
    return False


NEWTON_ITERATIONS = 4


@njit(cache=True, fastmath=False)
def _compression_rate(h0dot, dw, v_road, slope):
    """dΔT/dt = (∂h/∂t)/(cos φ + h_x·sin φ) [m/s], implicit differentiation of the crossing."""
    if abs(slope) < MIN_RAY_SLOPE:
        slope = MIN_RAY_SLOPE if slope >= 0.0 else -MIN_RAY_SLOPE
    return (h0dot + dw * v_road) / slope
ROOT_TOLERANCE_M = 1e-12


@njit(cache=True, fastmath=False)
def _bracketed_root(sp, cp, h0, rel, drum_r, curvature, r_w, l_in, l_b, f_a, f_b):
    """First crossing in [l_in, l_b] with f(l_in) > 0 ≥ f(l_b) (Illinois regula falsi)."""
    l_a = l_in
    side = 0
    l_ray = l_b
    for _ in range(60):
        l_ray = (l_a * f_b - l_b * f_a) / (f_b - f_a)
        h, hx, dw = _road_rel(sp * l_ray, h0, rel, drum_r, curvature)
        f = r_w - l_ray * cp - h
        if abs(f) < ROOT_TOLERANCE_M or l_b - l_a < ROOT_TOLERANCE_M:
            break
        if f > 0.0:
            l_a, f_a = l_ray, f
            if side == 1:
                f_b *= 0.5
            side = 1
        else:
            l_b, f_b = l_ray, f
            if side == -1:
                f_a *= 0.5
            side = -1
    return l_ray


@njit(cache=True, fastmath=False)
def ray_compression(sp, cp, h0, h0dot, v_road, rel, drum_r, curvature, r_w, r_t, guess):
    """Radial compression ΔT = r_wheel − l_TC [m] along one ray (unclipped), its rate [m/s], and l_TC.

    h0 is the flat road's height in the local frame, h0dot its rate; v_road the
    road's speed towards the wheel [m/s]; `rel` the cams from `relative_cams`.
    Where no cam can be under the ray the flat road gives l = (r_wheel − h0)/cos φ
    directly. Otherwise the crossing of ray and road, r_wheel − l·cos φ = h(l·sin φ),
    is found by Newton's method from `guess` (the ray's previous l, 0 for none),
    which tracks the same crossing from step to step; if Newton does not settle,
    the first crossing is bracketed and refined (Illinois regula falsi).
    """
    l_in = r_w - r_t
    l_cap = r_w + r_t  # beyond this a ray is far from contact; only its sign matters
    l_flat = (r_w - h0) / cp
    if not curvature and not _ray_meets_cam(sp, l_cap, rel):
        return r_w - min(l_flat, l_cap), h0dot / cp, 0.0
    l_ray = guess if guess > 0.0 else min(l_flat, l_cap)
    for _ in range(NEWTON_ITERATIONS):
        h, hx, dw = _road_rel(sp * l_ray, h0, rel, drum_r, curvature)
        f = r_w - l_ray * cp - h
        slope = cp + hx * sp
        if abs(f) < ROOT_TOLERANCE_M and l_in - r_t <= l_ray <= l_cap:
            return r_w - l_ray, _compression_rate(h0dot, dw, v_road, slope), l_ray
        if abs(slope) < MIN_RAY_SLOPE:
            break
        l_ray = l_ray + f / slope
        if not (l_in - r_t <= l_ray <= l_cap):
            break
    # Newton did not settle: bracket the first crossing.
    h, hx, dw = _road_rel(sp * l_in, h0, rel, drum_r, curvature)
    f_a = r_w - l_in * cp - h
    if f_a <= 0.0:
        return r_t, 0.0, 0.0  # fully compressed: clipped at r_tire
    l_b = l_cap if curvature else min(l_flat, l_cap)
    h, hx, dw = _road_rel(sp * l_b, h0, rel, drum_r, curvature)
    f_b = r_w - l_b * cp - h
    if f_b > 0.0:
        if l_b < l_cap:  # f_b is round-off above zero: the flat road is the crossing
            return r_w - l_b, h0dot / cp, l_b
        return r_w - l_b, 0.0, 0.0  # no crossing within reach: far from contact
    l_ray = _bracketed_root(sp, cp, h0, rel, drum_r, curvature, r_w, l_in, l_b, f_a, f_b)
    h, hx, dw = _road_rel(sp * l_ray, h0, rel, drum_r, curvature)
    return r_w - l_ray, _compression_rate(h0dot, dw, v_road, cp + hx * sp), l_ray


@njit(cache=True, fastmath=False)
def tire_area(h0, h0dot, v_road, rel, drum_r, curvature, r_w, r_t, sinp, cosp, volume, scratch):
    """Compressed area [m²] (or volume [m³]) of the ray tire and its rate, plus the force tilt.

    Returns (A, dA/dt, tan ψ, n_touching), ψ being the resultant's tilt from the
    vertical (positive: pushed away from the incoming road). `scratch` is a (3, n)
    work array holding each ray's unclipped ΔT, its rate, and its last l_TC (the
    next call's Newton start; zeros for none).
    """
    n = sinp.shape[0]
    dphi = math.pi / n
    r_mid = r_w - 0.5 * r_t
    fx = 0.0
    fy = 0.0
    touching = 0
    # Only rays that can reach the road, and their outer neighbours (for the edge
    # interpolation), need solving: at l = r_wheel a ray stands r_wheel·(1 − cos φ)
    # above the origin, and no road within reach is higher than h0 + the tallest cam.
    reach = r_w + r_t
    h_top = h0
    for j in range(rel.shape[0]):
        if rel[j, 0] <= reach and rel[j, 0] + rel[j, 1] >= -reach:
            h_top = max(h_top, h0 + max(rel[j, 2], 0.0))
    cos_min = 1.0 - h_top / r_w
    for i in range(n):
        needed = cosp[i] > cos_min or (i > 0 and cosp[i - 1] > cos_min) or \
            (i < n - 1 and cosp[i + 1] > cos_min)
        if not needed:
            scratch[0, i] = -r_t
            scratch[1, i] = 0.0
            scratch[2, i] = 0.0
            continue
        dt, rate, l_ray = ray_compression(sinp[i], cosp[i], h0, h0dot, v_road, rel, drum_r, curvature,
                                      r_w, r_t, scratch[2, i])
        scratch[2, i] = l_ray
        if dt >= r_t:
            dt, rate = r_t, 0.0
        scratch[0, i] = dt
        scratch[1, i] = rate
        if dt > 0.0:
            touching += 1
            g = segment_area(dt, r_t)[0] if volume else dt
            fx += g * sinp[i]
            fy += g * cosp[i]
    total = 0.0
    total_d = 0.0
    for i in range(n - 1):
        a, b = scratch[0, i], scratch[0, i + 1]
        ad, bd = scratch[1, i], scratch[1, i + 1]
        if a <= 0.0 and b <= 0.0:
            continue
        if volume:
            ga, gda = segment_area(max(a, 0.0), r_t)
            gb, gdb = segment_area(max(b, 0.0), r_t)
        else:
            ga, gda, gb, gdb = a, 1.0, b, 1.0
        if a > 0.0 and b > 0.0:
            total += 0.5 * dphi * (ga + gb)
            total_d += 0.5 * dphi * (gda * ad + gdb * bd)
            continue
        if b > 0.0:  # make a the touching end
            a, b, ad, bd, ga, gda = b, a, bd, ad, gb, gdb
        # The contact edge sits where the linear ΔT interpolant crosses zero:
        # the touching part of the cell is the fraction a/(a − b) of it.
        den = a - b
        frac = a / den
        frac_d = (a * bd - b * ad) / (den * den)
        total += 0.5 * dphi * ga * frac
        total_d += 0.5 * dphi * (gda * ad * frac + ga * frac_d)
    tilt = fx / fy if fy > 0.0 else 0.0
    return r_mid * total, r_mid * total_d, tilt, touching
