"""The suspension spring (thesis §2.3): linear, or the dyno table with two branches.

Table mode: the force is looked up at spring compression u + x_init on the
compression branch while the travel velocity is ≥ 0, else on the rebound branch,
and the static force at x_init (which carries the weight; gravity is left out of
the equations of motion) is subtracted so that zero travel is equilibrium.
Outside the table the end segments are extended linearly.
"""
from __future__ import annotations

from numba import njit


@njit(cache=True, fastmath=False)
def interp_linear_extrap(x, xs, fs):
    """Piecewise-linear f(x) through (xs, fs), extended by the end segments' slopes."""
    n = xs.shape[0]
    if x <= xs[0]:
        i = 0
    elif x >= xs[n - 1]:
        i = n - 2
    else:
        lo, hi = 0, n - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if xs[mid] <= x:
                lo = mid
            else:
                hi = mid
        i = lo
    t = (x - xs[i]) / (xs[i + 1] - xs[i])
    return fs[i] + t * (fs[i + 1] - fs[i])


@njit(cache=True, fastmath=False)
def spring_force(u, du, k, table, xc, fc, xr, fr, x_init, f_static):
    """Spring force [N], compression positive, at travel u [m] and travel velocity du [m/s].

    Linear: F = k·u (k [N/m]). Table: F = F_branch(u + x_init) − F_comp(x_init).
    """
    if not table:
        return k * u
    if du >= 0.0:
        return interp_linear_extrap(u + x_init, xc, fc) - f_static
    return interp_linear_extrap(u + x_init, xr, fr) - f_static
