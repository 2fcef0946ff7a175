"use strict";
// Trends on a plain canvas: drum speed on the left axis, temperatures on the right, each
// on a fixed scale per unit (°C 0–100, km/h 0–50) until the user zooms, so a flat
// 22 °C reads as flat, not as a cliff. A cursor under the pointer reads every curve. The
// temperature limits are drawn as bands (outside them is shaded), the time axis in clock time.
// The curves' colours keep clear of the alarm colours (red, yellow, blue): black, purple,
// teal, brown and slate.
const TREND_COLOURS = ["#17191c", "#6a3d9a", "#00798c", "#8c564b", "#5f6b7a", "#3b3b3b"];
const TICK_STEPS_S = [10, 30, 60, 120, 300, 600, 1800, 3600];

class TrendData {
  // one ring of samples shared by every plot
  constructor(tags, max) { this.tags = tags; this.max = max; this.t = []; this.v = Object.fromEntries(tags.map((k) => [k, []])); }
  load(snapshot) {
    this.t = snapshot.t_ns.slice();
    for (const k of this.tags) this.v[k] = (snapshot.values[k] || []).slice();
  }
  add(t, values) {
    this.t.push(t);
    for (const k of this.tags) this.v[k].push(values[k] ?? null);
    if (this.t.length > this.max) { this.t.shift(); for (const k of this.tags) this.v[k].shift(); }
  }
  nearest(t) {
    // index of the sample nearest to time t (binary search; samples are in time order)
    let lo = 0, hi = this.t.length - 1;
    while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (this.t[mid] < t) lo = mid; else hi = mid; }
    return Math.abs(this.t[lo] - t) <= Math.abs(this.t[hi] - t) ? lo : hi;
  }
}

class TrendPlot {
  constructor(canvas, data, opts) {
    this.canvas = canvas; this.data = data; this.o = opts;
    this.temps = opts.temperatures; this.speed = opts.speed || null;
    this.shown = new Set([...(this.speed ? [this.speed] : []), ...this.temps]);
    this.range = {}; this.cursor = null;
    for (const unit of ["°C", "km/h"]) this.range[unit] = (opts.scales[unit] || [0, 100]).slice();
    if (opts.legend) this.buildLegend();
    for (const z of opts.zoom || []) for (const b of z.querySelectorAll("button"))
      b.addEventListener("click", () => this.zoom(z.dataset.unit, b.dataset.zoom));
    if (opts.readout) {
      const move = (ev) => { const r = canvas.getBoundingClientRect(); this.cursor = ev.clientX - r.left; this.draw(); };
      canvas.addEventListener("pointermove", move);
      canvas.addEventListener("pointerdown", move);
      canvas.addEventListener("pointerleave", () => { this.cursor = null; this.draw(); });
    }
  }
  visible() { return this.o.current() === this.o.screen; }
  colour(k) { return TREND_COLOURS[this.data.tags.indexOf(k) % TREND_COLOURS.length]; }
  unitOf(k) { return k === this.speed ? "km/h" : "°C"; }
  buildLegend() {
    this.o.legend.replaceChildren(...this.data.tags.map((k) => {
      const b = document.createElement("button");
      b.type = "button"; b.className = "legend on"; b.dataset.tag = k; b.style.color = this.colour(k);
      b.textContent = "■ " + this.o.label(k);
      b.addEventListener("click", () => {
        if (this.shown.has(k)) this.shown.delete(k); else this.shown.add(k);
        b.classList.toggle("on", this.shown.has(k)); this.draw();
      });
      return b;
    }));
  }
  relabel() {
    // the legend in the panel's language, after a switch
    if (this.o.legend) for (const b of this.o.legend.children) b.textContent = "■ " + this.o.label(b.dataset.tag);
  }
  zoom(unit, how) {
    // in: half the span around the middle of what is shown; out: double it; reset: the fixed scale
    const fixed = this.o.scales[unit] || [0, 100], [lo, hi] = this.range[unit];
    if (how === "reset") this.range[unit] = fixed.slice();
    else {
      const mid = (lo + hi) / 2, span = (hi - lo) * (how === "in" ? 0.5 : 2);
      if (span >= 0.5 && span <= 4 * (fixed[1] - fixed[0])) this.range[unit] = [mid - span / 2, mid + span / 2];
    }
    this.draw();
  }
  resize() {
    const box = this.canvas.parentElement.getBoundingClientRect(), dpr = window.devicePixelRatio || 1;
    if (!box.width || !box.height) return;
    this.canvas.width = Math.round(box.width * dpr); this.canvas.height = Math.round(box.height * dpr);
    this.canvas.style.width = box.width + "px"; this.canvas.style.height = box.height + "px";
    this.scale = dpr; this.draw();
  }
  geometry() {
    const s = this.scale || 1, W = this.canvas.width / s, H = this.canvas.height / s;
    const font = Math.max(16, Math.round(H / 22));
    return { s, W, H, font, L: this.speed ? font * 3.6 : 6, R: font * 3.6, T: font * 2, B: font * 1.8 };
  }
  draw() {
    if (!this.scale || !this.visible()) return;
    const { s, W, H, font, L, R, T, B } = this.geometry(), g = this.canvas.getContext("2d"), d = this.data;
    g.setTransform(s, 0, 0, s, 0, 0);
    g.clearRect(0, 0, W, H);
    g.font = `${font}px system-ui, sans-serif`; g.lineWidth = 1;
    const y = (v, unit) => { const [lo, hi] = this.range[unit]; return T + (H - T - B) * (hi - v) / (hi - lo); };
    const rows = Math.max(1, Math.min(5, Math.floor((H - T - B) / (font * 1.5))));   // labels that do not overlap
    for (let i = 0; i <= rows; i++) {
      const yy = T + (H - T - B) * i / rows;
      g.strokeStyle = "#c2c5c9"; g.beginPath(); g.moveTo(L, yy); g.lineTo(W - R, yy); g.stroke();
      g.fillStyle = "#43474d";
      const [clo, chi] = this.range["°C"];
      g.textAlign = "left"; g.fillText(formatNumber(chi - (chi - clo) * i / rows, chi - clo < 10 ? 1 : 0, this.o.lang()), W - R + 4, yy + font / 3);
      if (this.speed) {
        const [klo, khi] = this.range["km/h"];
        g.textAlign = "right"; g.fillText(formatNumber(khi - (khi - klo) * i / rows, khi - klo < 10 ? 1 : 0, this.o.lang()), L - 4, yy + font / 3);
      }
    }
    g.textAlign = "left"; g.fillText("°C", W - R + 4, font * 0.95);
    if (this.speed) { g.textAlign = "right"; g.fillText("km/h", L - 4, font * 0.95); }
    const n = d.t.length;
    if (n < 2) return;
    const t0 = d.t[0], t1 = d.t[n - 1], span = Math.max(t1 - t0, 1);
    const x = (t) => L + (W - L - R) * (t - t0) / span;
    this.drawTimeAxis(g, t0, t1, x, T, H - B, font);
    g.save(); g.beginPath(); g.rect(L, T, W - L - R, H - T - B); g.clip();
    this.drawLimits(g, y, L, W - R, T, H - B);
    for (const k of d.tags) {
      if (!this.shown.has(k)) continue;
      const unit = this.unitOf(k), vals = d.v[k];
      g.strokeStyle = this.colour(k); g.lineWidth = 1.6; g.beginPath();
      let pen = false;
      for (let j = 0; j < n; j++) {
        const v = vals[j];
        if (v === null || v === undefined) { pen = false; continue; }
        if (pen) g.lineTo(x(d.t[j]), y(v, unit)); else g.moveTo(x(d.t[j]), y(v, unit));
        pen = true;
      }
      g.stroke();
    }
    g.restore();
    if (this.cursor !== null && this.cursor >= L && this.cursor <= W - R) this.drawCursor(g, t0 + (this.cursor - L) / (W - L - R) * span, x, T, H - B);
  }
  drawTimeAxis(g, t0, t1, x, top, bottom, font) {
    // clock times at round steps, as many as fit (about one label per 6 font heights)
    const spanS = (t1 - t0) / 1e9, width = x(t1) - x(t0), fit = Math.max(1, Math.floor(width / (font * 6)));
    const step = TICK_STEPS_S.find((s) => spanS / s <= fit) || TICK_STEPS_S[TICK_STEPS_S.length - 1];
    const labels = [];
    g.fillStyle = "#43474d"; g.textAlign = "center"; g.strokeStyle = "#c2c5c9";
    for (let s = Math.ceil(t0 / 1e9 / step) * step; s * 1e9 <= t1; s += step) {
      const xx = x(s * 1e9), d = new Date(s * 1000);
      const text = d.toLocaleTimeString(this.o.lang() === "sv" ? "sv-SE" : "en-GB", step < 60 ? {} : { hour: "2-digit", minute: "2-digit" });
      g.beginPath(); g.moveTo(xx, top); g.lineTo(xx, bottom); g.stroke();
      g.fillText(text, xx, bottom + font * 1.1);
      labels.push(text);
    }
    this.timeLabels = labels;
  }
  drawLimits(g, y, left, right, top, bottom) {
    // the shown thermometers' limits: the band outside them shaded, each limit a dashed line
    if (!this.o.limits || !this.shown.size) return;
    const lim = this.o.limits(this.temps.filter((k) => this.shown.has(k)));
    const uppers = lim.map((l) => l.upper).filter((v) => typeof v === "number");
    const lowers = lim.map((l) => l.lower).filter((v) => typeof v === "number");
    g.fillStyle = "rgba(200, 16, 46, 0.10)";
    if (uppers.length) { const yy = y(Math.min(...uppers), "°C"); g.fillRect(left, top, right - left, Math.max(0, yy - top)); }
    if (lowers.length) { const yy = y(Math.max(...lowers), "°C"); g.fillRect(left, yy, right - left, Math.max(0, bottom - yy)); }
    g.strokeStyle = "#6b0715"; g.setLineDash([6, 4]); g.lineWidth = 1.2;
    for (const v of new Set([...uppers, ...lowers])) { const yy = y(v, "°C"); g.beginPath(); g.moveTo(left, yy); g.lineTo(right, yy); g.stroke(); }
    g.setLineDash([]);
    this.limitLines = [...new Set([...uppers, ...lowers])].sort((a, b) => a - b);
  }
  drawCursor(g, t, x, top, bottom) {
    const d = this.data, j = d.nearest(t), cx = x(d.t[j]);
    g.strokeStyle = "#17191c"; g.setLineDash([4, 3]); g.beginPath(); g.moveTo(cx, top); g.lineTo(cx, bottom); g.stroke(); g.setLineDash([]);
    const parts = [formatClock(d.t[j], this.o.lang()).split(" ").pop()];
    for (const k of d.tags) {
      if (!this.shown.has(k)) continue;
      const v = d.v[k][j];
      parts.push(`${this.o.label(k)} ${formatNumber(v, this.unitOf(k) === "km/h" ? 2 : 1, this.o.lang())} ${this.unitOf(k)}`);
    }
    this.o.readout.textContent = parts.join("  ·  ");
    this.o.readout.dataset.index = j;
  }
}
