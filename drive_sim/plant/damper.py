"""The damper (thesis §2.4): two linear coefficients, or the dyno table.

Velocity is the travel velocity [m/s], positive in compression. Table mode
interpolates the ~36 dyno points (−1..+1 m/s) and, outside them, keeps the end
point's force-to-velocity ratio (a line through the origin), as the thesis does.
"""
from __future__ import annotations

from numba import njit

from drive_sim.plant.spring import interp_linear_extrap

MIN_SECANT_VELOCITY = 0.01
"""[m/s] below this the lag's coefficient uses the secant at this velocity."""


@njit(cache=True, fastmath=False)
def damper_force(v, c_comp, c_reb, table, tv, tf):
    """Damper force [N] at travel velocity v [m/s]: c_comp·v while v > 0, else c_reb·v (or the table)."""
    if not table:
        return c_comp * v if v > 0.0 else c_reb * v
    n = tv.shape[0]
    if v > tv[n - 1]:
        return tf[n - 1] / tv[n - 1] * v
    if v < tv[0]:
        return tf[0] / tv[0] * v
    return interp_linear_extrap(v, tv, tf)


@njit(cache=True, fastmath=False)
def damper_coefficient(v, c_comp, c_reb, table, tv, tf):
    """Equivalent coefficient F/v [N·s/m] at v, for the series-compliance lag c/k_s."""
    if not table:
        return c_comp if v > 0.0 else c_reb
    vv = v
    if abs(vv) < MIN_SECANT_VELOCITY:
        vv = MIN_SECANT_VELOCITY if v >= 0.0 else -MIN_SECANT_VELOCITY
    return max(damper_force(vv, c_comp, c_reb, table, tv, tf) / vv, 1e-9)
