"use strict";
// The panel: hand-laid screens in hmi.html, bound to tags by data-tag / data-kind, values
// pushed over one websocket. Every write goes to the server, which alone decides (role,
// CSRF token, access, limits); the checks here only give a quick message in the panel's
// language.
const state = {
  csrf: null, canWrite: false, lang: localStorage.getItem("camdrum.lang") || "sv", panel: null,
  values: {}, bound: {}, ws: null, next: 1, pending: {}, trendData: null, plots: [], screen: "overview",
  alarms: { standing: [], history: [] }, library: { programs: [], loaded: null, pending: null, program: null },
};

// -- texts ------------------------------------------------------------------------------

function t(key, args) {
  const entry = state.panel && state.panel.texts.ui[key];
  let text = entry ? entry[state.lang] : key;
  for (const [k, v] of Object.entries(args || {})) text = text.replaceAll(`{${k}}`, v);
  return text;
}

function listText(list, v) {
  // a code shown as text: the tag's text list, or 16#hex for a code the list does not know
  const entry = state.panel.texts.lists[list] || {};
  if (v === undefined || v === null) return "–";
  const known = entry[String(Number(v))];
  if (known) return known[state.lang];
  return typeof v === "number" && v > 9 ? "16#" + v.toString(16).toUpperCase().padStart(4, "0") : String(v);
}

function bi(texts) {
  // a {sv, en} pair from the server, in the panel's language
  return texts ? texts[state.lang] || texts.sv : "";
}

function applyTexts() {
  document.documentElement.lang = state.lang;
  for (const e of document.querySelectorAll("[data-t]")) e.textContent = t(e.dataset.t);
  for (const e of document.querySelectorAll("[data-t-title]")) e.title = t(e.dataset.tTitle);
  for (const e of document.querySelectorAll("[data-t-placeholder]")) e.placeholder = t(e.dataset.tPlaceholder);
  document.getElementById("lang").textContent = state.lang === "sv" ? "EN" : "SV";
  document.getElementById("role").textContent = t("role." + (state.session.lab ? "lab" : state.session.role));
  for (const [tag, v] of Object.entries(state.values)) show(tag, v);
  renderProgram();
  derived();
  renderAlarms();
  renderLibrary();
  for (const p of state.plots) { p.relabel(); p.draw(); }
}

// -- talking to the server ------------------------------------------------------------

function toast(kind, text) {
  // the message line under the screens: it never covers a value
  const e = document.getElementById("toast");
  e.className = kind; e.textContent = text;
  clearTimeout(toast.timer); toast.timer = setTimeout(() => { e.className = ""; e.textContent = ""; }, 8000);
}

function send(msg) {
  return new Promise((resolve) => {
    if (!state.ws || state.ws.readyState !== WebSocket.OPEN) { resolve({ ok: false, message: t("conn.none") }); return; }
    const id = state.next++;
    state.pending[id] = resolve;
    state.ws.send(JSON.stringify({ ...msg, id, csrf: state.csrf }));
  });
}

function resultText(r) {
  return r.say ? bi(r.say) : r.message;
}

async function press(tag, label) {
  // the answer names the button it answers
  const r = await send({ type: "press", tag });
  toast(r.ok ? "ok" : r.outcome === "unconfirmed" ? "warn" : "bad", (label ? label + ": " : "") + resultText(r));
}

async function write(tag, value, label) {
  const r = await send({ type: "write", tag, value });
  if (!r.ok) toast("bad", (label ? label + ": " : "") + resultText(r));
  return r;
}

function fieldLabel(box) {
  // what a message calls this entry: its own label, else its column and row ("Undre gräns T1")
  return box.dataset.label ? t(box.dataset.label) : box.dataset.entry;
}

// -- widgets ----------------------------------------------------------------------------

function el(tag, cls, text) {
  const e = document.createElement(tag);
  if (cls) e.className = cls;
  if (text !== undefined) e.textContent = text;
  return e;
}

function tagInfo(name) {
  return state.panel.tags[name];
}

function buildEntry(box) {
  // an entry field with the tag's limits and an OK button; checks locally, then asks the server
  const name = box.dataset.entry, info = tagInfo(name);
  if (!info) return;
  const input = el("input"); input.inputMode = "decimal"; input.autocomplete = "off";
  input.placeholder = [info.min, info.max].every((x) => x === null) ? "" :
    `${formatNumber(info.min, 0, state.lang)}…${formatNumber(info.max, 0, state.lang)}`;
  input.setAttribute("aria-label", name);
  const ok = el("button", "write", "OK"); ok.type = "button";
  const go = async () => {
    // a refused entry does not stay typed in the field: the message says what was typed and why
    const label = fieldLabel(box), typed = input.value;
    const refusal = checkEntry(name, typed);
    input.value = "";
    if (refusal) { toast("bad", `${label}: ${refusal}`); return; }
    const r = await write(name, typed.trim(), label);
    if (r.ok) toast("ok", t("entry.written", { field: label, value: formatNumber(r.value, info.type === "Real" ? 1 : 0, state.lang) + (info.unit ? " " + info.unit : "") }));
  };
  ok.addEventListener("click", go);
  input.addEventListener("keydown", (e) => { if (e.key === "Enter") go(); });
  input.disabled = ok.disabled = !state.canWrite;
  box.append(input, ok);
}

function checkEntry(name, text) {
  // the panel's own check, in its language; null if the server should be asked
  const info = tagInfo(name), p = parseTyped(text);
  if (!p.ok) return t(p.key, p.args);
  const v = p.value, unit = info.unit ? " " + info.unit : "";
  if (info.type !== "Real" && !Number.isInteger(v)) return t("entry.whole");
  if (info.min !== null && v < info.min) return t("entry.below", { value: text.trim(), limit: formatNumber(info.min, 0, state.lang) + unit });
  if (info.max !== null && v > info.max) return t("entry.above", { value: text.trim(), limit: formatNumber(info.max, 0, state.lang) + unit });
  for (const pair of state.panel.limit_pairs) {
    const lower = name === pair.lower ? v : state.values[pair.lower];
    const upper = name === pair.upper ? v : state.values[pair.upper];
    if ((name === pair.lower || name === pair.upper) && !(lower < upper))
      return t("entry.pair", { lower: formatNumber(lower, 1, state.lang) + unit, upper: formatNumber(upper, 1, state.lang) + unit });
  }
  return null;
}

function bind(e) {
  const tag = e.dataset.tag, kind = e.dataset.kind;
  (state.bound[tag] = state.bound[tag] || []).push(e);
  if (kind === "push") {
    e.disabled = !state.canWrite;
    e.addEventListener("click", () => press(tag, e.dataset.label ? t(e.dataset.label) : e.textContent.trim()));
  } else if (kind === "switch" || kind === "slide") {
    e.disabled = !state.canWrite;
    e.addEventListener("click", () => write(tag, !state.values[tag], e.dataset.label ? t(e.dataset.label) : undefined));
  }
}

function show(tag, v) {
  for (const e of state.bound[tag] || []) {
    const kind = e.dataset.kind;
    if (kind === "lamp") e.classList.toggle("on", !!v);
    else if (kind === "value") e.textContent = formatNumber(v, Number(e.dataset.digits || 0), state.lang);
    else if (kind === "text") e.textContent = listText(e.dataset.list, v);
    else if (kind === "switch") { e.classList.toggle("on", !!v); e.textContent = v ? t("switch.on") : t("switch.off"); }
    else if (kind === "slide") e.classList.toggle("on", !!v);
    else if (kind === "push") e.classList.toggle("held", !!v);
    else if (kind === "preset-active") e.classList.toggle("on", Number(v) === Number(e.dataset.preset));
  }
}

function setValues(values) {
  for (const [k, v] of Object.entries(values)) { state.values[k] = v; show(k, v); }
  if (Object.keys(values).some((k) => k.startsWith("Step") || k === "Steps_In_Program" || k === "Cycle_Number" || k === "Cycles_In_Program" || k === "Bench_State" || /^Preset\d_kmh$/.test(k))) renderSteps();
  derived();
}

function turning() {
  // values that mean something only while the drum is driven: the drive's run bit and output say so
  // (as hmi/run_state.py has it), also while a fault, which outranks them on the state line, stands
  const v = state.values, hz = Math.abs(v.Drive_Output_Hz || 0) > 0.2, runBit = (Number(v.Drive_Command) & 1) === 1;
  return ["running", "stopping"].includes(v.Bench_State) || (runBit && (hz || !!v.Program_Active));
}

// -- screens that repeat a row ------------------------------------------------------------

function buildRows() {
  const temps = document.getElementById("temp-rows");
  for (let n = 1; n <= 4; n++) {
    const tr = el("tr");
    tr.dataset.tc = n;
    tr.append(el("th", "", "T" + n));
    const now = el("td"); const box0 = el("div", "now"); const v = valueSpan(`TC${n}_C`, 1); v.classList.add("key");
    box0.append(v, gauge(`tc${n}`)); now.append(box0); tr.append(now);
    for (const side of ["Lower", "Upper"]) {
      const td = el("td", "limit");
      td.append(valueSpan(`TC${n}_${side}`, 1), " ");
      const box = el("span", "entry"); box.dataset.entry = `TC${n}_${side}`; box.dataset.label = `entry.tc_${side.toLowerCase()}_${n}`; td.append(box);
      tr.append(td);
    }
    const act = el("td"); const sw = el("button", "switch"); sw.type = "button"; sw.dataset.tag = `TC${n}_Active`; sw.dataset.kind = "switch"; sw.dataset.label = `entry.tc_active_${n}`; act.append(sw); tr.append(act);
    tr.append(lampCell(`TC${n}_Interval`, ""), lampCell(`TC${n}_Fault`, "fault"));
    temps.append(tr);
  }
  const ov = document.getElementById("ov-temps");
  for (let n = 1; n <= 4; n++) {
    const v = valueSpan(`TC${n}_C`, 1); v.classList.add("key"); v.dataset.tc = n;
    ov.append(el("span", "tc", "T" + n), v, gauge(`tc${n}`));
  }
  const presets = document.getElementById("preset-rows");
  for (let k = 1; k <= 7; k++) {
    const tr = el("tr");
    tr.append(el("th", "", String(k)));
    const nominal = el("td"); nominal.append(formatNumber(state.panel.preset_speeds_kmh[k - 1], 0, "sv"), " km/h"); tr.append(nominal);
    const cur = el("td"); cur.append(valueSpan(`Preset${k}_Hz`, 1), " Hz · ", valueSpan(`Preset${k}_kmh`, 2), " km/h"); tr.append(cur);
    const chg = el("td", "limit"); chg.append(valueSpan(`Preset${k}_Hz_New`, 1), el("span", "unit", "Hz"));
    const box = el("span", "entry"); box.dataset.entry = `Preset${k}_Hz_New`; box.dataset.label = `entry.preset_${k}`; chg.append(box); tr.append(chg);
    const send = el("td"); const b = el("button", "push send"); b.type = "button"; b.dataset.tag = `Preset${k}_Write`; b.dataset.kind = "push"; b.dataset.t = "vel.send_button"; b.dataset.label = `entry.preset_${k}`; send.append(b); tr.append(send);
    const act = el("td"); const lamp = el("span", "lamp"); lamp.dataset.tag = "Active_Preset"; lamp.dataset.kind = "preset-active"; lamp.dataset.preset = k; act.append(lamp); tr.append(act);
    presets.append(tr);
  }
}

function valueSpan(tag, digits) {
  const s = el("span", "v"); s.dataset.tag = tag; s.dataset.kind = "value"; s.dataset.digits = digits;
  return s;
}

function lampCell(tag, meaning) {
  const td = el("td"); const l = el("span", ("lamp " + meaning).trim()); l.dataset.tag = tag; l.dataset.kind = "lamp"; td.append(l);
  return td;
}

function gauge(kind) {
  // an analogue value's bar: its range, the value, marks at its limits (set in showGauges)
  const g = el("div", "gauge"); g.dataset.gauge = kind;
  g.append(el("div", "fill"), el("div", "mark lower"), el("div", "mark upper"));
  return g;
}

function place(g, value, lo, hi, marks, abnormal) {
  const at = (x) => (100 * Math.min(1, Math.max(0, (x - lo) / (hi - lo)))).toFixed(1) + "%";
  g.querySelector(".fill").style.width = typeof value === "number" ? at(value) : "0%";
  for (const [cls, x] of Object.entries(marks)) {
    const m = g.querySelector(".mark." + cls);
    if (!m) continue;
    m.classList.toggle("hidden", typeof x !== "number");
    if (typeof x === "number") m.style.left = at(x);
  }
  g.classList.toggle("abnormal", !!abnormal);
}

function showGauges() {
  const v = state.values, [tlo, thi] = state.panel.trends.scales["°C"] || [0, 100], [slo, shi] = state.panel.trends.scales["km/h"] || [0, 50];
  for (let n = 1; n <= 4; n++) {
    const value = v[`TC${n}_C`], lower = v[`TC${n}_Lower`], upper = v[`TC${n}_Upper`];
    const out = typeof value === "number" && (value > upper || value < lower);
    for (const g of document.querySelectorAll(`[data-gauge="tc${n}"]`)) place(g, value, tlo, thi, { lower, upper }, out);
    for (const e of document.querySelectorAll(`#ov-temps [data-tc="${n}"]`)) e.classList.toggle("abnormal-value", out);
  }
  for (const g of document.querySelectorAll('[data-gauge="speed"]')) place(g, v.Speed_Actual_kmh, slo, shi, { wanted: turning() ? v.Speed_Wanted_kmh : null }, false);
  const frac = v.Count_Limit ? Math.min(1, Math.max(0, (v.Rotations_Since_Reset ?? 0) / v.Count_Limit)) : 0;
  for (const g of document.querySelectorAll(".progress-gauge .fill")) g.style.width = (100 * frac).toFixed(1) + "%";
}

// -- the program screen -------------------------------------------------------------------

function renderProgram() {
  const p = state.library.program || state.panel.program;
  for (const e of document.querySelectorAll(".program-name")) e.textContent = p ? p.name : t("prog.none");
  const entry = state.library.programs.find((x) => x.id === state.library.loaded);
  for (const e of document.querySelectorAll(".version")) e.textContent = entry ? versionText(entry) : "";
  const pending = state.library.programs.find((x) => x.id === state.library.pending);
  for (const e of document.querySelectorAll(".pending-note")) {
    e.classList.toggle("hidden", !pending);
    e.textContent = pending ? t("lib.pending", { name: pending.program.name }) : "";
  }
  renderSteps();
}

function renderSteps() {
  // only the program's own steps; the one running, in this pass, highlighted
  const list = document.getElementById("steps"), v = state.values;
  const n = v.Steps_In_Program ?? (state.panel.program ? state.panel.program.steps.length : 0);
  const current = v.Step_Number || 0;
  // four rows, as many columns as the steps need; in three or four columns a step takes two lines
  // eight rows, a second column past eight steps
  const cols = n > 8 ? 2 : 1, running = turning() || !!v.Program_Active;
  list.style.setProperty("--cols", cols);
  list.classList.toggle("two", cols > 1);
  list.replaceChildren();
  for (let i = 1; i <= n; i++) {
    const preset = v[`Step${i}_Preset`], kmh = preset ? v[`Preset${preset}_kmh`] : undefined;
    // the step being run is marked only while the program runs; stopped, no step is "current"
    const li = el("li", running && i === current ? "current" : running && i < current ? "done" : "");
    li.dataset.step = i;
    li.append(el("span", "num", String(i)), el("span", "kmh", formatNumber(kmh, 0, state.lang)),
      el("span", "rot", formatNumber(v[`Step${i}_Rotations`], 0, state.lang)));
    list.append(li);
  }
  const ovStep = document.getElementById("ov-step");
  ovStep.textContent = running && current ? `${current} / ${n}` : "–";
  document.getElementById("ov-pass").textContent = running && v.Cycle_Number ? `${v.Cycle_Number} / ${v.Cycles_In_Program}` : "–";
  document.getElementById("pass-now").textContent = v.Cycle_Number ? String(v.Cycle_Number) : "–";
  document.getElementById("pass-total").textContent = v.Cycles_In_Program ? String(v.Cycles_In_Program) : "–";
}

function derived() {
  const v = state.values, c = state.panel.constants, live = turning();
  const left = Math.max(0, (v.Count_Limit ?? 0) - (v.Rotations_Since_Reset ?? 0));
  for (const e of document.querySelectorAll(".rotations-remaining")) e.textContent = v.Count_Limit === undefined ? "–" : formatNumber(left, 0, state.lang);
  // the wanted speed and the countdown mean something only while the drum is driven: stopped, they read "–"
  const time = live && v.Drum_Hz_Wanted > 0 ? formatDuration(v.Time_Remaining_s) : left ? "–" : formatDuration(0);
  for (const e of document.querySelectorAll(".time-remaining")) { e.textContent = time; e.classList.toggle("meaningless", time === "–"); }
  for (const e of document.querySelectorAll(".wanted-kmh")) {
    e.textContent = live ? formatNumber(v.Speed_Wanted_kmh, 2, state.lang) + " km/h" : "–";
    e.classList.toggle("meaningless", !live);
  }
  document.getElementById("drum-hz-wanted").textContent = live ? formatNumber(v.Drum_Hz_Wanted, 3, state.lang) : "–";
  document.getElementById("drum-hz-reached").textContent =
    v.Speed_Actual_kmh === undefined ? "–" : formatNumber(v.Speed_Actual_kmh / c.kmh_per_drum_hz, 3, state.lang);
  showRunState();
  showGauges();
  showTrip();
  const temps = state.panel.trends.temperatures.map((k) => v[k]).filter((x) => typeof x === "number");
  document.getElementById("hottest").textContent = temps.length ? formatNumber(Math.max(...temps), 1, state.lang) : "–";
}

const RUN_STATES = ["running", "stopping", "stopped", "refused", "fault"];

function showRunState() {
  const s = RUN_STATES.includes(state.values.Bench_State) ? state.values.Bench_State : "stopped", box = document.getElementById("run-state");
  box.className = s; box.dataset.state = s;
  box.querySelector(".word").textContent = t("state." + s);
}

function tripText(trip) {
  // which thermometer stopped the bench, its reading and the limit it crossed
  if (!trip || !trip.tc) return "";
  return t("trip." + trip.side, { tc: "T" + trip.tc, value: formatNumber(trip.value, 1, state.lang), limit: formatNumber(trip.limit, 1, state.lang) });
}

function showTrip() {
  const trip = state.values.Temp_Trip;
  document.getElementById("temp-trip").textContent = tripText(trip);
  for (const tr of document.querySelectorAll("#temp-rows tr")) tr.classList.toggle("tripped", !!trip && Number(tr.dataset.tc) === trip.tc);
}

// -- alarms -----------------------------------------------------------------------------

function renderAlarms() {
  renderBanner(state.alarms.standing);
  renderTopAlarms(state.alarms.standing);
  renderAlarmTable();
}

async function acknowledge(alarm) {
  const r = await send({ type: "ack", alarm });
  if (!r.ok) toast("bad", resultText(r));
}

// -- navigation -------------------------------------------------------------------------

function showScreen(id) {
  if (!document.getElementById("screen-" + id)) id = "overview";
  state.screen = id;
  for (const s of document.querySelectorAll(".screen")) s.classList.toggle("current", s.id === "screen-" + id);
  const tab = { library: "program", editor: "program" }[id] || id;
  for (const a of document.querySelectorAll("#nav a")) a.classList.toggle("current", a.dataset.screen === tab);
  for (const p of state.plots) p.resize();
}

function showInfo() {
  const info = state.panel.texts.info[state.screen];
  document.getElementById("info-title").textContent = t("nav." + state.screen);
  document.getElementById("info-text").textContent = info ? info[state.lang] : "";
  document.getElementById("info").showModal();
}

// -- live data --------------------------------------------------------------------------

function connect() {
  const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
  state.ws = ws;
  const conn = document.getElementById("conn");
  ws.onopen = () => { conn.className = "on"; conn.dataset.tTitle = "conn.on"; conn.title = t("conn.on"); };
  ws.onclose = async () => {
    conn.className = "off"; conn.dataset.tTitle = "conn.off"; conn.title = t("conn.off");
    const s = await fetch("/api/session").catch(() => null);
    if (s && s.status === 401) { location.href = "/"; return; }   // logged out or idled out
    setTimeout(connect, 2000);
  };
  ws.onmessage = (ev) => {
    const m = JSON.parse(ev.data);
    if (m.type === "hello") {
      setValues(m.values);
      state.trendData.load(m.trends);
      state.alarms = { standing: m.alarms.standing, history: m.alarms.history };
      state.library = m.library;
      renderAlarms();
      renderProgram();
      renderLibrary();
      for (const p of state.plots) p.draw();
    } else if (m.type === "values") setValues(m.values);
    else if (m.type === "trend") { state.trendData.add(m.t_ns, m.values); for (const p of state.plots) if (p.visible()) p.draw(); }
    else if (m.type === "alarms") {
      state.alarms.standing = m.standing;
      state.alarms.history.push(...m.events);
      renderAlarms();
    } else if (m.type === "library") {
      state.library = m;
      renderProgram();
      renderLibrary();
    } else if (m.type === "result") { const r = state.pending[m.id]; delete state.pending[m.id]; if (r) r(m); }
  };
}

async function main() {
  const s = await fetch("/api/session");
  if (!s.ok) { location.href = "/"; return; }
  state.session = await s.json();
  state.csrf = state.session.csrf; state.canWrite = state.session.can_write;
  state.panel = await (await fetch("/api/panel")).json();
  document.getElementById("user").textContent = state.session.user;
  document.body.classList.toggle("read-only", !state.canWrite);
  document.body.classList.toggle("can-edit", !!state.session.can_edit);
  document.getElementById("logout").addEventListener("click", async () => {
    await fetch("/logout", { method: "POST", headers: { "X-CSRF-Token": state.csrf } });
    location.href = "/";
  });
  document.getElementById("lang").addEventListener("click", () => {
    state.lang = state.lang === "sv" ? "en" : "sv";
    localStorage.setItem("camdrum.lang", state.lang);
    applyTexts();
  });
  document.getElementById("info-button").addEventListener("click", showInfo);
  document.getElementById("banner").addEventListener("click", () => { location.hash = "alarms"; });
  document.getElementById("ack-all").addEventListener("click", () => acknowledge("all"));
  document.getElementById("ack-all").disabled = !state.canWrite;
  for (const tab of document.querySelectorAll(".alarm-tools .tab")) tab.addEventListener("click", () => {
    for (const x of document.querySelectorAll(".alarm-tools .tab")) x.classList.toggle("current", x === tab);
    renderAlarmTable();
  });
  buildRows();
  buildEditor();
  for (const e of document.querySelectorAll("[data-entry]")) buildEntry(e);
  for (const e of document.querySelectorAll("[data-tag][data-kind]")) bind(e);
  const tr = state.panel.trends;
  state.trendData = new TrendData([tr.speed, ...tr.temperatures], tr.window_samples);
  state.plots.push(new TrendPlot(document.getElementById("trend"), state.trendData, {
    speed: tr.speed, temperatures: tr.temperatures, scales: tr.scales, units: tr.units,
    legend: document.getElementById("trend-legend"), readout: document.getElementById("trend-readout"),
    zoom: document.querySelectorAll("#screen-trend .zoom"), label: (k) => state.panel.tags[k] ? trendLabel(k) : k,
    lang: () => state.lang, screen: "trend", current: () => state.screen, limits: trendLimits,
  }));
  state.plots.push(new TrendPlot(document.getElementById("temp-trend"), state.trendData, {
    temperatures: tr.temperatures, scales: tr.scales, units: tr.units, label: trendLabel,
    lang: () => state.lang, screen: "temperature", current: () => state.screen, limits: trendLimits,
  }));
  applyTexts();
  const route = () => showScreen((location.hash || "#overview").slice(1));
  window.addEventListener("hashchange", route);
  window.addEventListener("resize", () => { for (const p of state.plots) p.resize(); });
  route();
  connect();
}

function trendLimits(keys) {
  // the limits of the thermometers shown (TC1_C: TC1_Lower, TC1_Upper)
  return keys.map((k) => /^TC(\d)_C$/.exec(k)).filter((m) => m)
    .map((m) => ({ lower: state.values[`TC${m[1]}_Lower`], upper: state.values[`TC${m[1]}_Upper`] }));
}

function trendLabel(k) {
  const m = /^TC(\d)_C$/.exec(k);
  return m ? "T" + m[1] : t("trend.speed");
}

main();
