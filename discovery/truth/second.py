"""A second truth simulator, written apart from `truth.model` and from the plant.

Where `truth.model` integrates x1, v1, x2, v2 with scipy's adaptive LSODA, a linear road table and
finite-difference Jacobians, this one is a fixed-step classical Runge–Kutta (RK4, 0.2 ms) of its own:
the quarter car in relative coordinates (suspension travel u and wheel height x2, x1 = x2 − u), the
front fork and the swingarm in x1, x2 with the fork's Jacobian written out by hand, the road from a
periodic table read by cubic Hermite (Catmull–Rom) interpolation with its exact derivative.

Its hidden effects take forms neither the library nor `truth.model` chose:

- `hertz_tire`: Hertzian contact F = k_h·δ^1.5 with Hunt–Crossley damping λ·δ^1.5·δ' (a tire
  that stiffens as it deflects and cannot pull), tangent stiffness k2 at rest;
- `gauss_envelope`, `triangle_envelope`: the road under a footprint of Gaussian or triangular
  pressure (the tire averages the road instead of resting on its highest point);
- `isothermal_air`: an air spring at constant temperature, p·V = const;
- `exp_stop`: an exponentially hardening stop F0·(exp((u − x0)/d) − 1) past x0;
- `dahl_friction`: Dahl's friction with an internal state, dF/dt = σ·(1 − F/F_c·sign(u'))·u';
- `bushing`: the damper in series with a rubber bushing that stiffens, k0·δ·(1 + (δ/δ0)²);
- `asym_tire_damping`: tire damping that differs when the tire compresses and recovers;
- `delay`: a pure transport delay of the travel signal;
- `drum_slip`: the drum off its nominal speed and drifting during the recording;
- `ovality`: an oval drum (a road height twice per revolution; out of the library);
- `shaker`: a measured force between the masses the run file does not list (a column).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

G = 9.81
DT_S = 2e-4
"""RK4 step [s]: the fastest mode here (the wheel on a Hertzian tire, ~45 Hz) has 110 steps a cycle."""
ROAD_POINTS = 16384


@dataclass
class Second:
    """Rig, drum and cams as the run file gives them, the hidden effects, and measured force columns."""

    rig: dict
    drum: dict
    cams: list[dict]
    hidden: dict[str, dict] = field(default_factory=dict)


def static_load(rig: dict) -> float:
    """Weight on the tire at rest [N]: the moment balance about the rig's pivot."""
    m1, m2 = rig["m1_kg"], rig["m2_kg"]
    if rig["type"] == "front_fork":
        a0, g0 = math.radians(rig.get("alpha0_deg", 0.0)), math.radians(rig.get("gamma0_deg", 20.0))
        reach = rig["l1_m"] * math.cos(a0) + rig["l3_m"] * math.sin(g0)
        return m2 * G + m1 * G * rig["l2_m"] * math.cos(a0) / reach
    if rig["type"] == "swingarm":
        return m2 * G + m1 * G * rig["l2_m"] / rig["c_m"][0]
    return (m1 + m2) * G


def _road_table(cams: list[dict], circ: float, hidden: dict) -> np.ndarray:
    """Road height [m] at ROAD_POINTS arc positions, after any enveloping filter (circular convolution)."""
    s = np.arange(ROAD_POINTS) * circ / ROAD_POINTS
    w = np.zeros(ROAD_POINTS)
    for c in cams:
        d = (s - c["s0_m"]) % circ
        inside = d < c["length_m"]
        w[inside] += c["height_m"] * np.sin(np.pi * d[inside] / c["length_m"]) ** 2  # = h/2·(1 − cos 2πd/L)
    if "ovality" in hidden:
        o = hidden["ovality"]
        w += o["e_m"] * np.cos(2.0 * s / (circ / (2 * math.pi)) + o["phase_rad"])
    ds = circ / ROAD_POINTS
    kernel = None
    if "gauss_envelope" in hidden:
        sig = hidden["gauss_envelope"]["sigma_m"]
        x = np.arange(-int(4 * sig / ds), int(4 * sig / ds) + 1) * ds
        kernel = np.exp(-0.5 * (x / sig) ** 2)
    elif "triangle_envelope" in hidden:
        a = hidden["triangle_envelope"]["half_length_m"]
        x = np.arange(-int(a / ds), int(a / ds) + 1) * ds
        kernel = 1.0 - np.abs(x) / a
    if kernel is not None:
        kernel = kernel / kernel.sum()
        w = np.real(np.fft.ifft(np.fft.fft(w) * np.fft.fft(np.roll(np.pad(kernel, (0, ROAD_POINTS - kernel.size)),
                                                                       -(kernel.size // 2)))))
        w -= w.min()
    return w


def _hermite(table: np.ndarray, x: float) -> tuple[float, float]:
    """Catmull–Rom value and derivative (per table step) of a periodic table at fractional index x."""
    n = table.size
    i = math.floor(x)
    f = x - i
    p0, p1, p2, p3 = table[(i - 1) % n], table[i % n], table[(i + 1) % n], table[(i + 2) % n]
    a = -0.5 * p0 + 1.5 * p1 - 1.5 * p2 + 0.5 * p3
    b = p0 - 2.5 * p1 + 2.0 * p2 - 0.5 * p3
    c = -0.5 * p0 + 0.5 * p2
    return ((a * f + b) * f + c) * f + p1, (3 * a * f + 2 * b) * f + c


def _fork(rig: dict):
    """u, xw and their partial derivatives in x1, x2 for the fork, by hand (α = α0 + x1/l2, γ = γ0 + x1/l2)."""
    l1, l2, l3 = rig["l1_m"], rig["l2_m"], rig["l3_m"]
    a0, g0 = math.radians(rig.get("alpha0_deg", 0.0)), math.radians(rig.get("gamma0_deg", 20.0))
    cx0 = l1 * math.cos(a0) + l3 * math.sin(g0)
    cy0 = l1 * math.sin(a0) - l3 * math.cos(g0)

    def geo(x1: float, x2: float):
        al, ga = a0 + x1 / l2, g0 + x1 / l2
        ca, sa, cg, sg = math.cos(al), math.sin(al), math.cos(ga), math.sin(ga)
        length = (l1 * sa - cy0 - x2) / cg  # top mount to wheel centre along the fork
        dl1 = (l1 * ca + length * sg) / (cg * l2)
        dl2 = -1.0 / cg
        xw = l1 * ca + length * sg - cx0
        dxw1 = (-l1 * sa + length * cg) / l2 + dl1 * sg
        dxw2 = dl2 * sg
        return l3 - length, -dl1, -dl2, xw, dxw1, dxw2
    return geo


def _swingarm(rig: dict):
    """u, xw and their derivatives for the swingarm: hardpoints turned by rotation matrices, derivatives numerically."""
    a, b, c, s = (np.array(rig[k], float) for k in ("a_m", "b_m", "c_m", "s_m"))
    l2 = rig["l2_m"]
    arm_b, arm_c = b - a, c - a
    r_c = math.hypot(*arm_c)
    rest = math.hypot(*(s - b))

    ax, ay, sx, sy, bx, by, cx, cy = (float(v) for v in (*a, *s, *arm_b, *arm_c))
    arm_angle = math.atan2(cy, cx)
    c_y0, c_x0 = float(c[1]), float(c[0])

    def turn(x: float, y: float, ang: float) -> tuple[float, float]:
        co, si = math.cos(ang), math.sin(ang)
        return co * x - si * y, si * x + co * y

    def pos(x1: float, x2: float):
        ph = x1 / l2
        a1x, a1y = turn(ax, ay, ph)
        s1x, s1y = turn(sx, sy, ph)
        # the arm's angle so that the wheel centre is at c_y + x2
        beta = math.asin(max(-1.0, min(1.0, (c_y0 + x2 - a1y) / r_c))) - arm_angle
        b1x, b1y = turn(bx, by, beta)
        c1x, _ = turn(cx, cy, beta)
        return rest - math.hypot(s1x - a1x - b1x, s1y - a1y - b1y), a1x + c1x - c_x0

    def geo(x1: float, x2: float):
        h = 2e-6
        u, xw = pos(x1, x2)
        up, wp = pos(x1 + h, x2)
        um, wm = pos(x1 - h, x2)
        vp, zp = pos(x1, x2 + h)
        vm, zm = pos(x1, x2 - h)
        return u, (up - um) / (2 * h), (vp - vm) / (2 * h), xw, (wp - wm) / (2 * h), (zp - zm) / (2 * h)
    return geo


def simulate_second(tr: Second, duration_s: float, force_columns: dict[str, np.ndarray] | None = None,
                    force_rate_hz: float = 1000.0, force_t0_s: float = 0.0) -> dict[str, np.ndarray]:
    """Integrate from rest on the drum; t, travel, sprung (x1), unsprung (x2) [m] every step, and whether
    the tire was off the road (`airborne`).

    `force_columns` (a `shaker` effect): the force [N] between the masses, sampled at `force_rate_hz`
    from simulated time `force_t0_s` (held at its first value before, its last after).
    """
    rig, h = tr.rig, tr.hidden
    radius = tr.drum.get("radius_m", 0.5305)
    circ = 2 * math.pi * radius
    v0 = tr.drum["speed_kmh"] / 3.6
    table = _road_table(tr.cams, circ, h)
    per_step = ROAD_POINTS / circ  # table index per metre
    m1, m2 = rig["m1_kg"], rig["m2_kg"]
    k1 = rig["spring"]["k_N_per_m"]
    c_comp, c_reb = rig["damper"]["c_compression_Ns_per_m"], rig["damper"]["c_rebound_Ns_per_m"]
    k2, c2 = rig["tire"]["k_N_per_m"], rig["tire"]["c_Ns_per_m"]
    n_eq = static_load(rig)
    quarter = rig["type"] == "quarter_car"
    geo = None if quarter else (_fork(rig) if rig["type"] == "front_fork" else _swingarm(rig))
    hz = h.get("hertz_tire")
    if hz is not None:
        delta_eq = 1.5 * n_eq / k2  # k_h·δ^1.5 = N_eq and 1.5·k_h·δ^0.5 = k2 at rest
        k_h = n_eq / delta_eq**1.5
        lam = c2 / delta_eq**1.5  # the run file's tire damping at rest
    slip = h.get("drum_slip")
    shaker = np.asarray(force_columns["shaker_N"]) if force_columns and "shaker" in h else None

    def arc(t: float) -> tuple[float, float]:
        if slip is None:
            return v0 * t, v0
        return v0 * slip["factor"] * (t + 0.5 * slip["drift_per_s"] * t * t), \
            v0 * slip["factor"] * (1 + slip["drift_per_s"] * t)

    last_tire = [0.0]

    def rhs(t: float, y: list[float]) -> list[float]:
        # quarter car: y = u, u', x2, x2', extra states; others: x1, x1', x2, x2', extra states
        if quarter:
            u, du, x2, v2 = y[0], y[1], y[2], y[3]
            j1, j2, xw, w1, w2 = -1.0, 1.0, 0.0, 0.0, 0.0
            v1 = v2 - du
        else:
            x1, v1, x2, v2 = y[0], y[1], y[2], y[3]
            u, j1, j2, xw, w1, w2 = geo(x1, x2)
            du = j1 * v1 + j2 * v2
        f = k1 * u + (c_comp if du > 0 else c_reb) * du
        extra = []
        if "isothermal_air" in h:
            p = h["isothermal_air"]
            f += p["p0A_N"] * (p["L_m"] / (p["L_m"] - min(u, 0.9 * p["L_m"])) - 1.0)
        if "exp_stop" in h and u > h["exp_stop"]["x0_m"]:
            e = h["exp_stop"]
            f += e["F0_N"] * (math.exp((u - e["x0_m"]) / e["d_m"]) - 1.0)
        k = 4
        if "dahl_friction" in h:
            d = h["dahl_friction"]
            ff = y[k]
            extra.append(d["sigma_N_per_m"] * (1.0 - ff / d["F_c_N"] * math.copysign(1.0, du)) * du)
            f += ff
            k += 1
        if "bushing" in h:
            bu = h["bushing"]
            delta = y[k]
            fb = bu["k0_N_per_m"] * delta * (1.0 + (delta / bu["delta0_m"]) ** 2)
            f += fb - (c_comp if du > 0 else c_reb) * du  # the damper's force is the bushing's
            extra.append(du - fb / (c_comp if fb > 0 else c_reb))
            k += 1
        if shaker is not None:
            i = min(max(int(round((t - force_t0_s) * force_rate_hz)), 0), shaker.size - 1)
            f += h["shaker"]["gain"] * shaker[i]
        s, vs = arc(t)
        w, dw = _hermite(table, (s + xw) * per_step)
        dw *= per_step
        rate = dw * (vs + w1 * v1 + w2 * v2) - v2  # rate of w − x2
        if hz is not None:
            delta = delta_eq + w - x2
            ft = (k_h * delta**1.5 + lam * delta**1.5 * rate if delta > 0 else 0.0)
            ft = max(ft, 0.0) - n_eq
        else:
            ct = c2
            if "asym_tire_damping" in h:
                a = h["asym_tire_damping"]
                ct = a["c_comp_Ns_per_m"] if rate > 0 else a["c_ext_Ns_per_m"]
            ft = k2 * (w - x2) + ct * rate
        last_tire[0] = ft
        a1 = -f * j1 / m1
        a2 = (-f * j2 + ft) / m2
        if quarter:
            return [du, a2 - a1, v2, a2, *extra]
        return [v1, a1, v2, a2, *extra]

    n_extra = ("dahl_friction" in h) + ("bushing" in h)
    n = int(duration_s / DT_S) + 1
    out = np.empty((n, 4))
    airborne = np.zeros(n, bool)
    y = [0.0] * (4 + n_extra)
    t = 0.0
    dt = DT_S
    for i in range(n):
        out[i] = y[:4]
        k1_ = rhs(t, y)
        airborne[i] = last_tire[0] <= -n_eq + 1e-9
        k2_ = rhs(t + 0.5 * dt, [a + 0.5 * dt * b for a, b in zip(y, k1_)])
        k3_ = rhs(t + 0.5 * dt, [a + 0.5 * dt * b for a, b in zip(y, k2_)])
        k4_ = rhs(t + dt, [a + dt * b for a, b in zip(y, k3_)])
        y = [a + dt / 6.0 * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(y, k1_, k2_, k3_, k4_)]
        t += dt
    ts = np.arange(n) * DT_S
    if quarter:
        travel, x2 = out[:, 0], out[:, 2]
        x1 = x2 - travel
    else:
        x1, x2 = out[:, 0], out[:, 2]
        travel = np.array([geo(a, b)[0] for a, b in zip(x1, x2)])
    return {"t": ts, "travel": travel, "sprung": x1, "unsprung": x2, "airborne": airborne}
