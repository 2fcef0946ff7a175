"""How far the simulation is from the measurement, and what the residual looks like.

Metrics (thesis §4, made numeric): RMSE and NRMSE (RMSE over the measured range)
of travel, of its Butterworth-filtered velocity, and of the per-revolution peaks;
a per-bump breakdown over the drum arc each cam occupies.

Residual characterisation: where in the drum revolution it sits (RMS per angle
bin), its spectrum (dominant frequencies, also as orders of the drum rotation),
its correlation with candidate signals, and the noise level it is compared with.
"""
from __future__ import annotations

import math

import numpy as np

from .signals import filtered_derivative, rmse


def diff_noise(r: np.ndarray) -> float:
    """Std of white noise in a residual, from its 1st, 2nd and 3rd differences (the smallest).

    For white noise of std σ the k-th difference has std σ·√C(2k, k) whatever k;
    smooth structure inflates the low orders only. The median absolute deviation
    keeps sharp events (bump edges) out.
    """
    out = []
    for order in (1, 2, 3):
        d = np.diff(r, order)
        out.append(1.4826 * np.median(np.abs(d - np.median(d))) / math.sqrt(math.comb(2 * order, order)))
    return float(min(out))


def structure(rms: float, sigma: float) -> float:
    """RMS of the part of a residual that is not noise [same unit]."""
    return float(np.sqrt(max(rms**2 - sigma**2, 0.0)))


def velocity_cutoff_hz(rate_hz: float) -> float:
    return min(40.0, 0.2 * rate_hz)


def fit_metrics(t: np.ndarray, meas: np.ndarray, sim: np.ndarray, rev: np.ndarray) -> dict[str, float]:
    """RMSE/NRMSE of the signal, its filtered velocity, and its per-revolution peaks."""
    span = float(np.ptp(meas)) or 1.0
    fc = velocity_cutoff_hz(1.0 / float(np.median(np.diff(t))))
    vm, vs = filtered_derivative(t, meas, fc), filtered_derivative(t, sim, fc)
    vspan = float(np.ptp(vm)) or 1.0
    peaks_m, peaks_s = [], []
    for r in np.unique(rev):
        sel = rev == r
        if sel.sum() < 5:
            continue
        peaks_m += [meas[sel].max(), meas[sel].min()]
        peaks_s += [sim[sel].max(), sim[sel].min()]
    pe = rmse(np.array(peaks_m), np.array(peaks_s)) if peaks_m else float("nan")
    tops = np.array(peaks_s[0::2]) - np.array(peaks_m[0::2]) if peaks_m else np.array([np.nan])
    bottoms = np.array(peaks_s[1::2]) - np.array(peaks_m[1::2]) if peaks_m else np.array([np.nan])
    return {
        "peak_high_bias": float(np.mean(tops)), "peak_low_bias": float(np.mean(bottoms)),
        "rmse": rmse(meas, sim), "nrmse": rmse(meas, sim) / span,
        "velocity_rmse": rmse(vm, vs), "velocity_nrmse": rmse(vm, vs) / vspan,
        "peak_rmse": pe, "peak_nrmse": pe / span,
    }


def per_bump(meas: np.ndarray, sim: np.ndarray, arc: np.ndarray, cams: list, circumference: float,
             after_m: float) -> list[dict]:
    """RMSE inside each cam's window: from its start to `after_m` of drum arc past its end."""
    out = []
    for i, cam in enumerate(cams):
        rel = (arc - cam.s0_m) % circumference
        sel = rel < cam.length_m + after_m
        out.append({"cam": i, "height_m": cam.height_m, "s0_m": cam.s0_m, "samples": int(sel.sum()),
                    "rmse": rmse(meas[sel], sim[sel]) if sel.any() else float("nan")})
    return out


def by_angle(res: np.ndarray, angle_deg: np.ndarray, bins: int = 36) -> dict:
    """RMS residual per drum-angle bin; the worst bins, and how concentrated it is."""
    idx = np.clip((angle_deg % 360.0 / (360.0 / bins)).astype(int), 0, bins - 1)
    rms = np.array([rmse(res[idx == b]) if np.any(idx == b) else 0.0 for b in range(bins)])
    order = np.argsort(rms)[::-1]
    total = float(np.sum(rms**2)) or 1.0
    return {"bin_deg": 360.0 / bins, "rms": rms.tolist(),
            "worst_deg": [float(b * 360.0 / bins) for b in order[:3]],
            "share_in_worst_quarter": float(np.sum(np.sort(rms**2)[::-1][: bins // 4]) / total)}


def spectrum(res: np.ndarray, rate_hz: float, drum_hz: float, top: int = 3) -> dict:
    """Dominant residual frequencies [Hz] and as orders of the drum rotation."""
    r = res - res.mean()
    win = np.hanning(r.size)
    p = np.abs(np.fft.rfft(r * win)) ** 2
    f = np.fft.rfftfreq(r.size, 1.0 / rate_hz)
    p[0] = 0.0
    peaks = np.argsort(p)[::-1][:top]
    share = float(np.sum(p[f < 3 * drum_hz + 1e-9]) / (np.sum(p) or 1.0))
    return {"dominant_hz": [float(f[k]) for k in peaks],
            "dominant_orders": [float(f[k] / drum_hz) if drum_hz > 0 else float("nan") for k in peaks],
            "share_below_3rd_order": share}


def correlations(res: np.ndarray, signals: dict[str, np.ndarray]) -> dict[str, float]:
    out = {}
    for name, s in signals.items():
        s = np.asarray(s, float)
        out[name] = float(np.corrcoef(res, s)[0, 1]) if np.std(s) > 0 and np.std(res) > 0 else 0.0
    return out


def time_trend(t: np.ndarray, res: np.ndarray) -> float:
    """Change of the residual's RMS from the first to the last third of the recording, over its mean."""
    n = t.size // 3
    a, b = rmse(res[:n]), rmse(res[-n:])
    return float((b - a) / max(0.5 * (a + b), 1e-12))
