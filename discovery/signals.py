"""Signal helpers shared by the dyno and suspension analyses.

Velocities are Butterworth-filtered derivatives, as the thesis took them from its
position signals: a zero-phase low-pass (`sosfiltfilt`) of the central difference.
"""
from __future__ import annotations

import numpy as np
from scipy.signal import butter, sosfiltfilt


def lowpass(t: np.ndarray, y: np.ndarray, cutoff_hz: float, order: int = 4) -> np.ndarray:
    """Zero-phase Butterworth low-pass of a uniformly sampled signal (t in s)."""
    fs = 1.0 / float(np.median(np.diff(t)))
    if cutoff_hz >= 0.45 * fs:
        return np.asarray(y, dtype=float).copy()
    sos = butter(order, cutoff_hz, fs=fs, output="sos")
    return sosfiltfilt(sos, y)


def filtered_derivative(t: np.ndarray, y: np.ndarray, cutoff_hz: float, order: int = 4) -> np.ndarray:
    """dy/dt [unit/s] by central differences, then a zero-phase Butterworth low-pass."""
    return lowpass(t, np.gradient(y, t), cutoff_hz, order)


def rmse(a: np.ndarray, b: np.ndarray | float = 0.0) -> float:
    return float(np.sqrt(np.mean((np.asarray(a) - b) ** 2)))
