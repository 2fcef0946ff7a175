"""The road: the drum surface with cosine cams bolted on it (SPEC §5).

Cams are packed as rows ``(s0_m, length_m, height_m)`` of a float64 array so the
compiled kernel can read them. The drum is periodic: arc position s is taken
modulo the circumference 2πR.

A tire that wraps the profile feels an *effective* road instead of the cams (Zegelaar's
rigid ring, Schmeitz's effective road inputs): `effective_road` tabulates it once per run
over the circumference, and `table_height` reads it in the kernel.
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


@njit(cache=True, fastmath=False)
def table_height(s, table, circumference):
    """Height [m] and slope [-] of a tabulated road at arc s [m]: row i at s = i·C/n, periodic, linear."""
    n = table.shape[0]
    x = (s % circumference) / circumference * n
    i = int(x)
    a = x - i
    i = i % n
    j = (i + 1) % n
    return (1.0 - a) * table[i, 0] + a * table[j, 0], (1.0 - a) * table[i, 1] + a * table[j, 1]


@njit(cache=True, fastmath=False)
def ring_dilation(w, ds, radius):
    """The height of a rigid ring of `radius` [m] resting on the periodic profile w (grid step ds [m]).

    h(s) = max over |x| ≤ R of w(s + x) − (R − √(R² − x²)): the ring touches the highest point
    it can reach, so it rises before a bump is under its centre and rounds a sharp top. On a
    flat road it is the road.
    """
    n = w.shape[0]
    half = min(int(radius / ds), n // 2)
    out = w.copy()
    for k in range(1, half + 1):
        x = k * ds
        drop = radius - math.sqrt(max(radius * radius - x * x, 0.0))
        for i in range(n):
            a = w[(i + k) % n] - drop
            b = w[(i - k) % n] - drop
            if a > out[i]:
                out[i] = a
            if b > out[i]:
                out[i] = b
    return out


ROAD_TABLE_STEP_M = 1e-3
"""Arc step of the effective-road table [m]: a 12 cm cam gets 120 points (height error ~1e-5 m)."""


def effective_road(cams: np.ndarray, circumference: float, ring_radius_m: float, footprint_m: float,
                   step_m: float = ROAD_TABLE_STEP_M) -> np.ndarray:
    """(n, 2) table of the effective road's height [m] and slope [-] over one circumference.

    The cams' profile, lifted by a rigid ring of `ring_radius_m` (`ring_dilation`), then
    averaged over a footprint of `footprint_m` by a Hann window (the contact patch feels the
    mean height under it); either may be 0 (that part off).
    """
    n = max(int(round(circumference / step_m)), 16)
    ds = circumference / n
    w = road_profile(np.arange(n) * ds, cams, circumference)
    if ring_radius_m > 0.0:
        w = ring_dilation(w, ds, ring_radius_m)
    taps = int(footprint_m / ds)
    if taps >= 2:
        win = np.hanning(taps + 2)[1:-1]
        ker = np.zeros(n)
        ker[: win.size] = win / win.sum()
        ker = np.roll(ker, -(win.size // 2))  # centred: the footprint straddles the contact point
        w = np.fft.irfft(np.fft.rfft(w) * np.fft.rfft(ker), n)
    slope = (np.roll(w, -1) - np.roll(w, 1)) / (2.0 * ds)
    return np.column_stack([w, slope])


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
