"use strict";
// A small trend plot on a canvas: drum speed on the left axis, temperatures on the right.
const TREND_COLOURS = ["#f0f3f8", "#ff7b54", "#ffd166", "#06d6a0", "#4cc9f0", "#c77dff", "#ef476f", "#a0c4ff"];

class Trend {
  constructor(canvas, legend, tags, speedTag) {
    this.canvas = canvas; this.tags = tags; this.speedTag = speedTag;
    this.t = []; this.v = Object.fromEntries(tags.map((k) => [k, []]));
    legend.replaceChildren(...tags.map((k, i) => {
      const s = document.createElement("span");
      s.style.color = TREND_COLOURS[i % TREND_COLOURS.length];
      s.textContent = "■ " + k + (k === speedTag ? " (km/h, vänster)" : " (°C, höger)");
      return s;
    }));
  }
  load(snapshot) {
    this.t = snapshot.t_ns.slice();
    for (const k of this.tags) this.v[k] = (snapshot.values[k] || []).slice();
    this.draw();
  }
  add(t, values, max) {
    this.t.push(t);
    for (const k of this.tags) this.v[k].push(values[k]);
    if (this.t.length > max) { this.t.shift(); for (const k of this.tags) this.v[k].shift(); }
  }
  range(keys) {
    let lo = Infinity, hi = -Infinity;
    for (const k of keys) for (const x of this.v[k]) if (x !== null && x !== undefined) { lo = Math.min(lo, x); hi = Math.max(hi, x); }
    if (!isFinite(lo)) return [0, 1];
    if (hi - lo < 1) { lo -= 0.5; hi += 0.5; }
    return [lo, hi];
  }
  draw() {
    const c = this.canvas, g = c.getContext("2d"), W = c.width, H = c.height, L = 48, R = 48, T = 10, B = 22;
    g.clearRect(0, 0, W, H);
    g.strokeStyle = "#333c4c"; g.fillStyle = "#8a96a8"; g.font = "11px sans-serif"; g.lineWidth = 1;
    const temps = this.tags.filter((k) => k !== this.speedTag);
    const [slo, shi] = this.range([this.speedTag]), [tlo, thi] = this.range(temps);
    for (let i = 0; i <= 4; i++) {
      const y = T + (H - T - B) * i / 4;
      g.beginPath(); g.moveTo(L, y); g.lineTo(W - R, y); g.stroke();
      g.textAlign = "right"; g.fillText((shi - (shi - slo) * i / 4).toFixed(1), L - 4, y + 4);
      g.textAlign = "left"; g.fillText((thi - (thi - tlo) * i / 4).toFixed(1), W - R + 4, y + 4);
    }
    const n = this.t.length;
    if (n < 2) return;
    const t0 = this.t[0], span = Math.max(this.t[n - 1] - t0, 1);
    g.textAlign = "center"; g.fillText("−" + (span / 1e9).toFixed(0) + " s", L, H - 6); g.fillText("nu", W - R, H - 6);
    this.tags.forEach((k, i) => {
      const [lo, hi] = k === this.speedTag ? [slo, shi] : [tlo, thi];
      g.strokeStyle = TREND_COLOURS[i % TREND_COLOURS.length]; g.lineWidth = 1.5; g.beginPath();
      let pen = false;
      for (let j = 0; j < n; j++) {
        const x = this.v[k][j];
        if (x === null || x === undefined) { pen = false; continue; }
        const px = L + (W - L - R) * (this.t[j] - t0) / span, py = T + (H - T - B) * (hi - x) / (hi - lo);
        if (pen) g.lineTo(px, py); else g.moveTo(px, py);
        pen = true;
      }
      g.stroke();
    });
  }
}
