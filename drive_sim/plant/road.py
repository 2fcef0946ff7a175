"""The road: the drum surface with cosine cams bolted on it (SPEC §5).

Cams are packed as rows ``(s0_m, length_m, height_m)`` of a float64 array so the
compiled kernel can read them. The drum is periodic: arc position s is taken
modulo the circumference 2πR.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

CAM_S0, CAM_LENGTH, CAM_HEIGHT = 0, 1, 2


@njit(cache=True, fastmath=False)
def road_height(s, cams, circumference):
    """Cam height w(s) [m] and slope dw/ds [-] at drum arc position s [m].

    Cosine cam (SPEC §5): w = h/2·(1 − cos(2π(s − s0)/L)) for s0 ≤ s ≤ s0 + L, else 0.
    """
    w = 0.0
    dw = 0.0
    for i in range(cams.shape[0]):
        ds = (s - cams[i, CAM_S0]) % circumference
        length = cams[i, CAM_LENGTH]
        if ds < length:
            k = 2.0 * math.pi / length
            h = cams[i, CAM_HEIGHT]
            w += 0.5 * h * (1.0 - math.cos(k * ds))
            dw += 0.5 * h * k * math.sin(k * ds)
    return w, dw


@njit(cache=True, fastmath=False)
def drum_drop(x, radius):
    """How far the drum surface falls below its top at horizontal offset x [m] (curvature option)."""
    if abs(x) >= radius:
        return radius
    return radius - math.sqrt(radius * radius - x * x)


def pack_cams(cams) -> np.ndarray:
    """Config cams -> (n, 3) float64 array of (s0_m, length_m, height_m)."""
    rows = [(c.s0_m, c.length_m, c.height_m) for c in cams]
    return np.array(rows, dtype=np.float64).reshape(len(rows), 3)


def road_profile(s: np.ndarray, cams: np.ndarray, circumference: float) -> np.ndarray:
    """Vectorised w(s) [m] for plots and checks (same equation as `road_height`)."""
    s = np.asarray(s, dtype=float)
    w = np.zeros_like(s)
    for s0, length, h in cams:
        ds = np.mod(s - s0, circumference)
        on = ds < length
        w[on] += 0.5 * h * (1.0 - np.cos(2.0 * np.pi * ds[on] / length))
    return w
