"""The independent truth simulator (see the package docstring).

State: x1, v1, x2, v2 (sprung along its arc / unsprung vertical [m, m/s]), the Bouc–Wen
mount's deflection and hysteretic variable, the oil and body temperatures. The masses
move as in SPEC §5 (m·x'' = generalised forces; travel u(x1, x2) by the rig's
geometry); every effect below is written out here, not taken from the plant.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp
from scipy.signal import butter, lfilter

G = 9.81


@dataclass
class Truth:
    """Rig, drum and cams as the run file gives them, plus the hidden effects (name -> parameters)."""

    rig: dict
    drum: dict
    cams: list[dict]
    hidden: dict[str, dict] = field(default_factory=dict)


# --- geometry: travel u(x1, x2) and the wheel's horizontal shift --------------------------

def _fork(g: dict, x1: float, x2: float) -> tuple[float, float]:
    """Fork compression and wheel shift: the beam turns by x1/l2, the wheel slides on the fork axis."""
    a0, g0 = math.radians(g.get("alpha0_deg", 0.0)), math.radians(g.get("gamma0_deg", 20.0))
    da = x1 / g["l2_m"]
    top = np.array([g["l1_m"] * math.cos(a0 + da), g["l1_m"] * math.sin(a0 + da)])
    axis = np.array([math.sin(g0 + da), -math.cos(g0 + da)])  # fork direction, top mount -> wheel
    c0 = np.array([g["l1_m"] * math.cos(a0), g["l1_m"] * math.sin(a0)]) + g["l3_m"] * np.array([math.sin(g0), -math.cos(g0)])
    # the wheel centre is on the axis at the height c0_y + x2: top + L·axis
    length = (c0[1] + x2 - top[1]) / axis[1]
    return g["l3_m"] - length, float(top[0] + length * axis[0] - c0[0])


def _swingarm(g: dict, x1: float, x2: float) -> tuple[float, float]:
    """Shock compression (rest length − length) and wheel shift, by rotating hardpoint vectors."""
    def rot(v, ang):
        c, s = math.cos(ang), math.sin(ang)
        return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])
    a, b, c, s = (np.array(g[k], float) for k in ("a_m", "b_m", "c_m", "s_m"))
    da = x1 / g["l2_m"]
    a1, s1 = rot(a, da), rot(s, da)
    arm_c, arm_b = c - a, b - a
    # swingarm angle β so the wheel centre sits at c_y + x2
    r = float(np.hypot(*arm_c))
    beta = math.asin(max(-1.0, min(1.0, (c[1] + x2 - a1[1]) / r))) - math.atan2(arm_c[1], arm_c[0])
    b1 = a1 + rot(arm_b, beta)
    c1 = a1 + rot(arm_c, beta)
    return float(np.hypot(*(s - b)) - np.hypot(*(s1 - b1))), float(c1[0] - c[0])


def geometry(rig: dict, x1: float, x2: float) -> tuple[float, float]:
    if rig["type"] == "front_fork":
        return _fork(rig, x1, x2)
    if rig["type"] == "swingarm":
        return _swingarm(rig, x1, x2)
    return x2 - x1, 0.0


def jacobian(rig: dict, x1: float, x2: float, h: float = 1e-6) -> tuple[float, float, float, float]:
    """∂u/∂x1, ∂u/∂x2, ∂xw/∂x1, ∂xw/∂x2 by central differences (exact for the quarter car)."""
    if rig["type"] == "quarter_car":
        return -1.0, 1.0, 0.0, 0.0
    u1p, w1p = geometry(rig, x1 + h, x2)
    u1m, w1m = geometry(rig, x1 - h, x2)
    u2p, w2p = geometry(rig, x1, x2 + h)
    u2m, w2m = geometry(rig, x1, x2 - h)
    return (u1p - u1m) / (2 * h), (u2p - u2m) / (2 * h), (w1p - w1m) / (2 * h), (w2p - w2m) / (2 * h)


def static_load(rig: dict) -> float:
    """N_eq [N] by the moment balance of the rig (the run file's meaning of its geometry)."""
    m1, m2 = rig["m1_kg"], rig["m2_kg"]
    if rig["type"] == "front_fork":
        a0, g0 = math.radians(rig.get("alpha0_deg", 0.0)), math.radians(rig.get("gamma0_deg", 20.0))
        xw = rig["l1_m"] * math.cos(a0) + rig["l3_m"] * math.sin(g0)
        return m2 * G + m1 * G * rig["l2_m"] * math.cos(a0) / xw
    if rig["type"] == "swingarm":
        return m2 * G + m1 * G * rig["l2_m"] / rig["c_m"][0]
    return (m1 + m2) * G


# --- the road, and the enveloping filters ----------------------------------------------------

def cam_profile(s: np.ndarray, cams: list[dict], circ: float) -> np.ndarray:
    w = np.zeros_like(s)
    for c in cams:
        ds = np.mod(s - c["s0_m"], circ)
        on = ds < c["length_m"]
        w[on] += 0.5 * c["height_m"] * (1 - np.cos(2 * np.pi * ds[on] / c["length_m"]))
    return w


def ring_envelope(s: np.ndarray, w: np.ndarray, radius: float) -> np.ndarray:
    """Rigid-ring enveloping: the height of a ring of `radius` resting on the profile, above its lowest point.

    h(s) = max_x [w(s + x) − (R − √(R² − x²))] over |x| < R: the ring touches the highest
    point of the profile it can reach, so a bump lifts it before the bump is under its centre.
    """
    ds = float(s[1] - s[0])
    half = int(radius / ds)
    xs = np.arange(-half, half + 1) * ds
    return _highest_contact(w, radius - np.sqrt(np.maximum(radius**2 - xs**2, 0.0)))


def _highest_contact(w: np.ndarray, drop: np.ndarray) -> np.ndarray:
    """max_k [w(s + x_k) − drop_k] over a rigid shape's symmetric samples x_k, the profile periodic on the drum."""
    half = (drop.size - 1) // 2
    wp = np.concatenate([w[-half:], w, w[:half]])
    out = np.full_like(w, -np.inf)
    for k, d in enumerate(drop):
        out = np.maximum(out, wp[k:k + w.size] - d)
    return out


def elliptic_cams(s: np.ndarray, w: np.ndarray, a: float, b: float, c: float, spacing: float) -> np.ndarray:
    """Tandem elliptical cams (Schmeitz): two cams |x/a|^c + |y/b|^c = 1, `spacing` apart, averaged."""
    ds = float(s[1] - s[0])
    half = int(a / ds)
    xs = np.arange(-half, half + 1) * ds
    env = _highest_contact(w, b * (1 - np.clip(1 - np.abs(xs / a) ** c, 0, 1) ** (1 / c)))
    shift = round(0.5 * spacing / ds)
    return 0.5 * (np.roll(env, shift) + np.roll(env, -shift))


# --- simulation --------------------------------------------------------------------------

def simulate_truth(tr: Truth, duration_s: float, out_rate_hz: float = 2000.0) -> dict[str, np.ndarray]:
    """Integrate the truth from rest on the drum; travel/sprung/unsprung [m] at `out_rate_hz`."""
    rig, h = tr.rig, tr.hidden
    R = tr.drum.get("radius_m", 0.5305)
    circ = 2 * math.pi * R
    v_drum = tr.drum["speed_kmh"] / 3.6
    s_grid = np.linspace(0.0, circ, 8192, endpoint=False)
    w_grid = cam_profile(s_grid, tr.cams, circ)
    if "obstacle" in h:
        w_grid += cam_profile(s_grid, [h["obstacle"]], circ)
    if "ring_enveloping" in h:
        w_grid = ring_envelope(s_grid, w_grid, h["ring_enveloping"]["radius_m"])
        w_grid -= w_grid.min()
    if "elliptic_cams" in h:
        e = h["elliptic_cams"]
        w_grid = elliptic_cams(s_grid, w_grid, e["a_m"], e["b_m"], e["c"], e["spacing_m"])
        w_grid -= w_grid.min()
    slope_grid = np.gradient(w_grid, s_grid[1] - s_grid[0])
    m1, m2 = rig["m1_kg"], rig["m2_kg"]
    k1 = rig["spring"]["k_N_per_m"]
    cc, cr = rig["damper"]["c_compression_Ns_per_m"], rig["damper"]["c_rebound_Ns_per_m"]
    k2, c2 = rig["tire"]["k_N_per_m"], rig["tire"]["c_Ns_per_m"]
    n_eq = static_load(rig)
    d_eq = n_eq / k2

    def road(s):
        x = (s % circ) / circ * s_grid.size
        i = int(x) % s_grid.size
        j = (i + 1) % s_grid.size
        a = x - int(x)
        w = (1 - a) * w_grid[i] + a * w_grid[j]
        dw = (1 - a) * slope_grid[i] + a * slope_grid[j]
        if "runout" in h:
            e, ph = h["runout"]["e_m"], h["runout"]["phase_rad"]
            w += e * math.cos(s / R + ph)
            dw += -e / R * math.sin(s / R + ph)
        return w, dw

    def speed(t):
        f = h.get("speed_ripple", {})
        return v_drum * f.get("factor", 1.0) * (1 + f.get("ripple", 0.0) * math.sin(2 * math.pi * t * v_drum / circ))

    def arc(t):
        f = h.get("speed_ripple", {})
        if not f:
            return v_drum * t
        omega = 2 * math.pi * v_drum / circ
        return v_drum * f["factor"] * (t + f["ripple"] * (1 - math.cos(omega * t)) / omega)

    def rhs(t, y):
        x1, v1, x2, v2, dm, z, temp_oil, temp_body = y
        j11, j12, jw1, jw2 = jacobian(rig, x1, x2)
        u, xw = geometry(rig, x1, x2)
        du = j11 * v1 + j12 * v2
        fs = k1 * u
        if "polytropic_air" in h:
            p = h["polytropic_air"]
            vol = p["V0_m3"] - p["A_m2"] * min(u, 0.9 * p["V0_m3"] / p["A_m2"])
            fs += p["p0_Pa"] * p["A_m2"] * ((p["V0_m3"] / vol) ** p["n"] - 1)
        if "elastomer_stop" in h and u > h["elastomer_stop"]["x0_m"]:
            e = h["elastomer_stop"]
            d = u - e["x0_m"]
            fs += e["k_N_per_m2"] * d * d * (1 + d / e["d_m"])
        c_scale = 1.0
        if "fade" in h:
            c_scale = math.exp(-h["fade"]["beta_per_K"] * (temp_oil - 20.0))
        dd = dz = 0.0
        if "bouc_wen" in h:
            # damper in series with a hysteretic mount: F = k_m·(α·δ + (1 − α)·z_y·z), damper speed v_d = F/c
            b = h["bouc_wen"]
            f_mount = b["k_N_per_m"] * (b["alpha"] * dm + (1 - b["alpha"]) * b["z_y_m"] * z)
            c_here = (cc if du - 0.0 > 0 else cr) * c_scale
            v_d = f_mount / c_here
            dd = du - v_d
            dz = dd / b["z_y_m"] * (1 - abs(z) ** b["n"] * (b["beta"] * math.copysign(1.0, dd * z) + b["gamma"]))
            fd = f_mount
        else:
            fd = (cc if du > 0 else cr) * c_scale * du
        ffr = 0.0
        if "stribeck" in h:
            st = h["stribeck"]
            ffr = (st["F_c_N"] + (st["F_s_N"] - st["F_c_N"]) * math.exp(-(du / st["v_s_m_per_s"]) ** 2)) * \
                math.tanh(du / 0.01) + st["sigma2_Ns_per_m"] * du
        f_susp = fs + fd + ffr
        s = arc(t) + xw
        w, dw = road(s)
        v_rel = speed(t) + jw1 * v1 + jw2 * v2
        defl = d_eq + w - x2
        rate = dw * v_rel - v2
        c_tire = h["tire_damping"]["c_Ns_per_m"] if "tire_damping" in h else c2
        if "unilateral_tire" in h:
            f_tire = max(k2 * defl + c_tire * rate, 0.0) - n_eq if defl > 0 else -n_eq
        else:
            f_tire = k2 * (w - x2) + c_tire * rate
        power = fd * du
        dto = dtb = 0.0
        if "fade" in h:
            f = h["fade"]
            dto = (power - f["G_ob_W_per_K"] * (temp_oil - temp_body)) / f["C_oil_J_per_K"]
            dtb = (f["G_ob_W_per_K"] * (temp_oil - temp_body) - f["G_amb_W_per_K"] * (temp_body - 20.0)) / f["C_body_J_per_K"]
        return [v1, -f_susp * j11 / m1, v2, (-f_susp * j12 + f_tire) / m2, dd, dz, dto, dtb]

    t_out = np.arange(0.0, duration_s, 1.0 / out_rate_hz)
    sol = solve_ivp(rhs, (0.0, duration_s), [0, 0, 0, 0, 0, 0, 20.0, 20.0], method="LSODA", t_eval=t_out,
                    max_step=5e-4, rtol=1e-7, atol=1e-9)
    if not sol.success:
        raise RuntimeError(f"truth integration failed: {sol.message}")
    x1, x2 = sol.y[0], sol.y[2]
    travel = np.array([geometry(rig, a, b)[0] for a, b in zip(x1, x2)])
    if "sensor_2nd_order" in h:
        sf = h["sensor_2nd_order"]
        bb, aa = butter(2, sf["f_c_hz"], fs=out_rate_hz)
        travel = lfilter(bb, aa, travel)
    return {"t": sol.t, "travel": travel, "sprung": x1, "unsprung": x2}
