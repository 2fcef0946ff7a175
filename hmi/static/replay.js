"use strict";
// The replay page: the cursor (a position: record r, network k) lives here; the server answers
// read-only questions about the trace, which may hold millions of scans and is never loaded whole.
const R = { pos: null, info: null, bps: [], view: null };

const $ = (id) => document.getElementById(id);
function el(tag, cls, text) { const e = document.createElement(tag); if (cls) e.className = cls; if (text !== undefined) e.textContent = text; return e; }

function val(v) {
  if (v === true || v === false) return el("span", "bool " + v, v ? "TRUE" : "FALSE");
  if (v === null || v === undefined) return el("span", "num", "–");
  return el("span", "num", typeof v === "number" && !Number.isInteger(v) ? v.toFixed(3) : JSON.stringify(v));
}
function marks(row) {
  const box = el("span");
  if (row.forced) box.append(el("span", "mark forced", "F"));
  if (row.modified) box.append(el("span", "mark modified", "M"));
  if (row.changed) box.append(el("span", "mark changed", "ändrad"));
  return box;
}
async function get(path) {
  const r = await fetch(path);
  const body = await r.json().catch(() => ({ error: "unexpected reply" }));
  return { ok: r.ok, body };
}

const at = (pos) => `r=${pos[0]}&k=${pos[1]}`;
const fmtTime = (s) => s >= 3600 ? `${Math.floor(s / 3600)} h ${Math.floor(s % 3600 / 60)} min` : s >= 60 ? `${Math.floor(s / 60)} min ${(s % 60).toFixed(1)} s` : `${s.toFixed(3)} s`;

async function go(pos) {
  const { ok, body: v } = await get(`/api/view?${at(pos)}`);
  if (!ok) return;
  R.view = v; R.pos = v.pos;
  $("where").textContent = `${v.kind === "scan" ? "scan " + v.scan : v.kind} · post ${v.record - v.first_record + 1}/${v.end_record - v.first_record} · t = ${fmtTime(v.t_rel_ns / 1e9)}`;
  const slider = $("time-slider");
  if (document.activeElement !== slider) slider.value = Math.round(v.t_rel_ns / 1e6);
  $("time-now").textContent = fmtTime(v.t_rel_ns / 1e9);
  $("net-title").textContent = `Nätverk ${v.network}: ${v.title}`;
  const info = [];
  if (v.hmi_writes.length) info.push("HMI-skrivningar: " + v.hmi_writes.map(([t, x]) => `${t} := ${JSON.stringify(x)}`).join(", "));
  if (v.modifies.length) info.push("Modify: " + v.modifies.map(([t, x]) => `${t} := ${JSON.stringify(x)}`).join(", "));
  if (Object.keys(v.forces).length) info.push("Forcerat: " + Object.entries(v.forces).map(([t, x]) => `${t} = ${JSON.stringify(x)}`).join(", "));
  $("record-info").textContent = info.join(" · ");
  const nl = $("network-list"); nl.replaceChildren();
  for (const n of v.networks) {
    const li = el("li", (n.n === v.network ? "current " : "") + (R.bps.includes("network " + n.n) ? "bp" : ""), `${n.n} ${n.title}`);
    li.dataset.network = n.n;
    li.addEventListener("click", () => go(n.pos));
    nl.append(li);
  }
  const reads = $("reads").querySelector("tbody"); reads.replaceChildren();
  for (const r of v.reads) {
    const tr = el("tr", r.changed ? "changed" : ""); tr.dataset.tag = r.tag;
    const td = el("td"); td.append(val(r.value));
    const m = el("td"); m.append(marks(r));
    tr.append(el("td", "", r.tag), td, m); reads.append(tr);
  }
  const writes = $("writes").querySelector("tbody"); writes.replaceChildren();
  for (const w of v.writes) {
    const tr = el("tr", w.changed ? "changed" : ""); tr.dataset.tag = w.tag;
    const a = el("td"); a.append(val(w.old)); const b = el("td"); b.append(val(w.new));
    const m = el("td"); m.append(marks(w));
    const name = el("td", "", w.tag); name.title = "Varför?"; name.style.cursor = "pointer";
    name.addEventListener("click", () => { $("why-tag").value = w.tag; why(); });
    tr.append(name, a, b, m); writes.append(tr);
  }
  $("externals").textContent = v.externals.length ? "Externa resultat: " + v.externals.map(([k, x]) => `${k} → ${JSON.stringify(x)}`).join("; ") : "";
  showLad(await get(`/api/lad?${at(v.pos)}`), "");
  const watch = $("watch").querySelector("tbody"); watch.replaceChildren();
  for (const [t, x] of Object.entries(v.values)) { const tr = el("tr"); const td = el("td"); td.append(val(x)); tr.append(el("td", "", t), td); watch.append(tr); }
}

function renderWhy(node) {
  const box = el("div", "node");
  const where = node.network !== null ? `N${node.network} ${node.title}` : node.source;
  const head = el("div", "head");
  head.append(el("strong", "", node.tag + " "), val(node.old), document.createTextNode(" → "), val(node.new),
              document.createTextNode(` · scan ${node.scan ?? node.kind} · ${where}`));
  head.title = "gå till steget";
  head.addEventListener("click", () => go(node.pos));
  box.append(head);
  if (node.inputs.length) box.append(el("div", "note", "ingångar som ändrades: " + node.inputs.map((i) => `${i.tag} ${JSON.stringify(i.before)} → ${JSON.stringify(i.value)}`).join(", ")));
  if (node.externals.length) box.append(el("div", "note", "externa resultat: " + node.externals.map((x) => x.key).join(", ")));
  if (node.note) box.append(el("div", "note", node.note));
  if (node.causes.length) { const ul = el("ul"); for (const c of node.causes) { const li = el("li"); li.append(renderWhy(c)); ul.append(li); } box.append(ul); }
  return box;
}

// The network as LAD with the program status of the step (or of a change the why query found).
function showLad({ ok, body }, caption) {
  const box = $("lad");
  if (!ok || !body.svg) { box.replaceChildren(); $("lad-caption").textContent = ok ? (body.error || "") : ""; return; }
  const svg = new DOMParser().parseFromString(body.svg, "image/svg+xml").documentElement;
  box.replaceChildren(document.importNode(svg, true));
  $("lad-caption").textContent = caption || (body.error ? "status: " + body.error : "");
}

async function why() {
  const tag = $("why-tag").value.trim();
  if (!tag) return;
  const { ok, body } = await get(`/api/why?tag=${encodeURIComponent(tag)}&${at(R.pos)}`);
  $("why").replaceChildren(ok ? renderWhy(body) : el("p", "error", body.error));
  if (ok && body.source === "network") {
    const lad = await get(`/api/lad?${at(R.pos)}&why=${encodeURIComponent(tag)}`);
    showLad(lad, `Varför ${tag}: nätverk ${body.network}, scan ${body.scan}; inramat: kontakterna som avgjorde`);
  }
}

function renderBps() {
  const ul = $("bp-list"); ul.replaceChildren();
  R.bps.forEach((b, i) => {
    const li = el("li", "", "● " + b + "  ✕"); li.title = "ta bort";
    li.addEventListener("click", () => { R.bps.splice(i, 1); renderBps(); go(R.pos); });
    ul.append(li);
  });
}

async function move(kind, dir) {
  const { ok, body } = await get(`/api/${kind}?${at(R.pos)}&dir=${dir}`);
  if (ok) go(body.pos);
}

async function runToBreakpoint() {
  const q = R.bps.map((b) => "&bp=" + encodeURIComponent(b)).join("");
  $("bp-hit").textContent = "Söker …";
  const { body } = await get(`/api/run?${at(R.pos)}${q}`);
  $("bp-hit").textContent = body.hit ? "Stannade vid: " + body.hit
    : body.complete ? "Ingen brytpunkt träffades: slutet av spåret"
    : "Ingen träff ännu: sökte fram hit (kör igen för att fortsätta)";
  go(body.pos);
}

async function main() {
  const { body: info } = await get("/api/info");
  R.info = info;
  $("trace-name").textContent = info.name;
  $("tag-names").replaceChildren(...info.tags.map((t) => { const o = el("option"); o.value = t; return o; }));
  const slider = $("time-slider");
  slider.max = Math.max(0, Math.round((info.t1_ns - info.t0_ns) / 1e6));
  $("time-end").textContent = fmtTime((info.t1_ns - info.t0_ns) / 1e9);
  slider.addEventListener("change", async () => go((await get(`/api/seek?t=${slider.value}`)).body.pos));
  slider.addEventListener("input", () => { $("time-now").textContent = fmtTime(slider.value / 1e3); });
  $("scan-form").addEventListener("submit", async (e) => {
    e.preventDefault();
    const { ok, body } = await get(`/api/seek?scan=${encodeURIComponent($("scan-input").value)}`);
    $("scan-error").textContent = ok ? "" : body.error;
    if (ok) go(body.pos);
  });
  $("next").addEventListener("click", () => move("step", 1));
  $("prev").addEventListener("click", () => move("step", -1));
  $("next-scan").addEventListener("click", () => move("scan", 1));
  $("prev-scan").addEventListener("click", () => move("scan", -1));
  $("run").addEventListener("click", runToBreakpoint);
  $("bp-form").addEventListener("submit", async (e) => {
    e.preventDefault();
    const text = $("bp-input").value.trim();
    const { ok, body } = await get(`/api/breakpoint?bp=${encodeURIComponent(text)}`);
    $("bp-error").textContent = ok ? "" : body.error;
    if (ok) { R.bps.push(body.text); $("bp-input").value = ""; renderBps(); go(R.pos); }
  });
  $("why-form").addEventListener("submit", (e) => { e.preventDefault(); why(); });
  document.addEventListener("keydown", (e) => {
    if (e.target.tagName === "INPUT") return;
    if (e.key === "ArrowRight") move("step", 1);
    if (e.key === "ArrowLeft") move("step", -1);
  });
  go(info.first);
}
main();
