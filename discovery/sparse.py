"""Sparse regression over a term library, kept only on held-out gain and parsimony.

STLSQ (sequentially thresholded least squares, the SINDy optimiser of Brunton, Proctor
and Kutz 2016): solve the least-squares problem on unit-RMS columns, drop every term
whose coefficient is below a threshold λ, solve again on what is left, repeat until the
support stops changing. Sweeping λ from small to large gives a path of ever smaller
term sets; each is refitted on the training rows and scored on the held-out rows, and
the smallest set whose held-out error is within `TOLERANCE` of the best set's (and
that beats the empty set by at least `min_gain`) is kept: a term stays only if the
data not used for fitting want it.

Plain numpy: the problem here is one small dense least-squares solve per support
(a few dozen columns), and PySINDy's model class expects measured state derivatives,
which a recording of travel alone does not give (see docs/discovery.md).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TOLERANCE = 0.05
"""A smaller term set is preferred while its held-out RMSE is within this fraction of the best set's."""


@dataclass
class SparseFit:
    support: tuple[int, ...]
    """indices of the kept columns"""
    coef: np.ndarray
    """coefficient of every column (zeros off the support), in the columns' own units"""
    test_rmse: float
    base_test_rmse: float
    path: list[tuple[tuple[int, ...], float]]
    """every support tried along the λ path, with its held-out RMSE"""

    @property
    def gain(self) -> float:
        return 1.0 - self.test_rmse / self.base_test_rmse if self.base_test_rmse > 0 else 0.0


def _lstsq(X: np.ndarray, y: np.ndarray) -> np.ndarray:
    if X.shape[1] == 0:
        return np.zeros(0)
    return np.linalg.lstsq(X, y, rcond=None)[0]


def stlsq(X: np.ndarray, y: np.ndarray, threshold: float, max_iter: int = 10) -> np.ndarray:
    """STLSQ on columns already scaled to unit RMS: coefficients with |ξ| < threshold are zeroed."""
    keep = np.ones(X.shape[1], dtype=bool)
    xi = np.zeros(X.shape[1])
    for _ in range(max_iter):
        xi = np.zeros(X.shape[1])
        xi[keep] = _lstsq(X[:, keep], y)
        new = keep & (np.abs(xi) >= threshold)
        if np.array_equal(new, keep):
            break
        keep = new
    xi[~keep] = 0.0
    return xi


def select(X: np.ndarray, y: np.ndarray, train: np.ndarray, test: np.ndarray, min_gain: float = 0.0,
           max_terms: int = 4, n_thresholds: int = 40) -> SparseFit:
    """The sparse term set that the held-out rows support (see the module docstring)."""
    scale = np.sqrt(np.mean(X[train] ** 2, axis=0))
    usable = scale > 0
    Xs = np.zeros_like(X)
    Xs[:, usable] = X[:, usable] / scale[usable]
    Xt, yt = Xs[train], y[train]
    full = _lstsq(Xt[:, usable], yt)
    top = float(np.max(np.abs(full))) if full.size else 0.0
    base = float(np.sqrt(np.mean(y[test] ** 2)))
    path: dict[tuple[int, ...], float] = {(): base}
    if top > 0:
        for lam in np.geomspace(top * 1e-3, top, n_thresholds):
            xi = np.zeros(X.shape[1])
            xi[usable] = stlsq(Xt[:, usable], yt, lam)
            sup = tuple(int(i) for i in np.flatnonzero(usable)[np.flatnonzero(xi[usable])])
            if len(sup) > max_terms or sup in path:
                continue
            c = _lstsq(Xt[:, list(sup)], yt)
            path[sup] = float(np.sqrt(np.mean((y[test] - Xs[test][:, list(sup)] @ c) ** 2)))
    best = min(path.values())
    ok = [s for s, r in path.items() if r <= best * (1 + TOLERANCE)]
    support = min(ok, key=lambda s: (len(s), path[s]))
    if support and path[support] > (1 - min_gain) * base:
        support = ()
    coef = np.zeros(X.shape[1])
    if support:
        coef[list(support)] = _lstsq(Xt[:, list(support)], yt) / scale[list(support)]
    return SparseFit(support, coef, path[support], base, sorted(path.items(), key=lambda kv: len(kv[0])))
