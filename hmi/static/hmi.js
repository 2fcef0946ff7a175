"use strict";
// The HMI page: screens built from /api/layout, values pushed over one websocket.
// Every write goes to the server, which alone decides (role, CSRF token, access, limits).
const state = { csrf: null, canWrite: false, values: {}, items: {}, ws: null, next: 1, pending: {}, trend: null, trendMax: 6000 };

function fmt(v, type) {
  if (v === undefined || v === null) return "–";
  if (type === "Real") return Number(v).toFixed(2);
  return String(v);
}

function toast(ok, text) {
  const t = document.getElementById("toast");
  t.className = ok ? "ok" : "bad"; t.textContent = text;
  clearTimeout(toast.timer); toast.timer = setTimeout(() => { t.className = ""; }, 4000);
}

function send(msg) {
  return new Promise((resolve) => {
    if (!state.ws || state.ws.readyState !== WebSocket.OPEN) { resolve({ ok: false, message: "no connection to the HMI server" }); return; }
    const id = state.next++;
    state.pending[id] = resolve;
    state.ws.send(JSON.stringify({ ...msg, id, csrf: state.csrf }));
  });
}

function el(tag, cls, text) {
  const e = document.createElement(tag);
  if (cls) e.className = cls;
  if (text !== undefined) e.textContent = text;
  return e;
}

function buildWidget(it, compact) {
  // the widget of one tag; `compact` (a table cell) leaves out the label and the tag name
  const box = el(compact ? "td" : "div", (compact ? "cell" : "item") + " w-" + it.widget);
  box.dataset.tag = it.name; box.title = it.label + " (" + it.name + ")";
  if (!compact) box.append(el("div", "label", it.label));
  const row = el("div", "row");
  if (it.widget === "lamp") {
    row.append(el("span", "lamp"));
  } else if (it.widget === "display") {
    row.append(el("span", "value"), el("span", "unit", it.unit));
  } else if (it.widget === "switch") {
    const b = el("button", "switch off", "Av"); b.type = "button"; b.disabled = !state.canWrite;
    b.addEventListener("click", async () => {
      const r = await send({ type: "write", tag: it.name, value: !state.values[it.name] });
      if (!r.ok) toast(false, r.message);
    });
    row.append(b);
  } else if (it.widget === "button") {
    const b = el("button", "push", it.caption); b.type = "button"; b.disabled = !state.canWrite;
    b.addEventListener("click", async () => { const r = await send({ type: "press", tag: it.name }); toast(r.ok, r.message); });
    row.append(b);
  } else if (it.widget === "entry") {
    row.append(el("span", "value"), el("span", "unit", it.unit));
    const form = el("div", "entry");
    const inp = el("input"); inp.inputMode = "decimal"; inp.disabled = !state.canWrite; inp.setAttribute("aria-label", it.label);
    inp.placeholder = [it.min, it.max].every((x) => x === null) ? "" : `${it.min ?? "…"} – ${it.max ?? "…"}`;
    const b = el("button", "write", "OK"); b.type = "button"; b.disabled = !state.canWrite;
    const go = async () => {
      const r = await send({ type: "write", tag: it.name, value: inp.value });
      toast(r.ok, r.message); if (r.ok) inp.value = "";
    };
    b.addEventListener("click", go);
    inp.addEventListener("keydown", (e) => { if (e.key === "Enter") go(); });
    form.append(inp, b);
    box.append(row, form);
    if (!compact) box.append(el("div", "name", it.name));
    return box;
  }
  box.append(row);
  if (!compact) box.append(el("div", "name", it.name));
  return box;
}

function buildTable(t) {
  const table = el("table", "family"); table.dataset.family = t.title;
  const head = el("tr"); head.append(el("th", "", ""));
  for (const c of t.columns) head.append(el("th", "", c));
  const thead = el("thead"); thead.append(head); table.append(thead);
  const body = el("tbody");
  for (const r of t.rows) {
    const tr = el("tr"); tr.append(el("th", "", r.label));
    for (const it of r.cells) {
      if (it === null) { tr.append(el("td")); continue; }
      state.items[it.name] = it; tr.append(buildWidget(it, true));
    }
    body.append(tr);
  }
  table.append(body);
  return table;
}

function show(v, name) {
  const it = state.items[name]; if (!it) return;
  for (const box of document.querySelectorAll(`[data-tag="${CSS.escape(name)}"]`)) {
    if (it.widget === "lamp") box.querySelector(".lamp").classList.toggle("on", !!v);
    else if (it.widget === "switch") { const b = box.querySelector(".switch"); b.className = "switch " + (v ? "on" : "off"); b.textContent = v ? "På" : "Av"; }
    else if (it.widget === "button") box.classList.toggle("active", !!v);
    else box.querySelector(".value").textContent = fmt(v, it.type);
  }
}

function setValues(values) {
  for (const [k, v] of Object.entries(values)) { state.values[k] = v; show(v, k); }
}

function showScreen(id) {
  for (const s of document.querySelectorAll(".screen")) s.classList.toggle("current", s.id === "screen-" + id);
  for (const b of document.querySelectorAll("button.nav")) b.classList.toggle("current", b.dataset.screen === id);
  document.getElementById("trend-box").hidden = !["program", "velocity", "temperature"].includes(id);
  document.getElementById("alarm-box").hidden = id !== "root";
  if (state.trend) state.trend.draw();
}

function showAlarms(active, history) {
  const banner = document.getElementById("alarm-banner");
  banner.hidden = active.length === 0;
  banner.textContent = active.length ? "Larm: " + active.join(", ") : "";
  if (history) {
    const body = document.querySelector("#alarm-history tbody");
    for (const rec of history) {
      const tr = el("tr", rec.state);
      tr.append(el("td", "", new Date(rec.t_ns / 1e6).toLocaleString("sv-SE")), el("td", "", rec.text), el("td", "", rec.state === "raised" ? "aktiv" : "återställd"));
      body.prepend(tr);
    }
  }
}

function connect() {
  const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
  state.ws = ws;
  const conn = document.getElementById("conn");
  ws.onopen = () => { conn.textContent = "online"; conn.className = "badge on"; };
  ws.onclose = async () => {
    conn.textContent = "offline"; conn.className = "badge off";
    const s = await fetch("/api/session").catch(() => null);
    if (s && s.status === 401) { location.href = "/"; return; }   // logged out or idled out
    setTimeout(connect, 2000);
  };
  ws.onmessage = (ev) => {
    const m = JSON.parse(ev.data);
    if (m.type === "hello") {
      setValues(m.values);
      state.trendMax = Math.max(m.trends.t_ns.length, 6000);
      state.trend.load(m.trends);
      showAlarms(m.alarms.active, m.alarms.history);
    } else if (m.type === "values") setValues(m.values);
    else if (m.type === "trend") { state.trend.add(m.t_ns, m.values, state.trendMax); if (!document.getElementById("trend-box").hidden) state.trend.draw(); }
    else if (m.type === "alarms") showAlarms(m.active, m.events);
    else if (m.type === "result") { const r = state.pending[m.id]; delete state.pending[m.id]; if (r) r(m); }
  };
}

async function main() {
  const s = await fetch("/api/session");
  if (!s.ok) { location.href = "/"; return; }
  const sess = await s.json();
  state.csrf = sess.csrf; state.canWrite = sess.can_write;
  document.getElementById("user").textContent = sess.user;
  document.getElementById("role").textContent = sess.lab ? "lab (endast läsning)" : sess.role;
  document.getElementById("logout").addEventListener("click", async () => {
    await fetch("/logout", { method: "POST", headers: { "X-CSRF-Token": state.csrf } });
    location.href = "/";
  });
  const layout = await (await fetch("/api/layout")).json();
  const nav = document.getElementById("nav"), main = document.getElementById("screens");
  for (const sc of layout.screens) {
    const b = el("button", "nav", sc.title); b.type = "button"; b.dataset.screen = sc.id;
    b.addEventListener("click", () => { location.hash = sc.id; });
    nav.append(b);
    const sec = el("section", "screen"); sec.id = "screen-" + sc.id;
    sec.append(el("h1", "", sc.title));
    const grid = el("div", "grid");
    for (const it of sc.items) { state.items[it.name] = it; grid.append(buildWidget(it, false)); }
    sec.append(grid);
    for (const t of sc.tables) sec.append(buildTable(t));
    main.append(sec);
  }
  state.trend = new Trend(document.getElementById("trend"), document.getElementById("trend-legend"), sess.trend_tags, sess.trend_speed);
  connect();
  const route = () => showScreen((location.hash || "#root").slice(1));
  window.addEventListener("hashchange", route);
  route();
}
main();
