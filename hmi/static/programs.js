"use strict";
// The program library (one button per program, as on the thesis's panel) and the engineer's
// editor. The server alone decides: it checks the role, every field against its limits, and
// loads a chosen program only while the drum stands (otherwise it waits for the stop).

async function post(route, body) {
  const r = await fetch(route, { method: "POST", headers: { "Content-Type": "application/json", "X-CSRF-Token": state.csrf }, body: JSON.stringify(body) })
    .catch(() => null);
  if (!r) return { ok: false, message: t("conn.none") };
  return r.json().catch(() => ({ ok: false, message: `HTTP ${r.status}` }));
}

function versionText(entry) {
  if (entry.source === "shipped") return t("lib.shipped");
  return t("lib.version", { version: entry.version, user: entry.saved_by, when: shortClock(entry.saved_ns) });
}

function renderLibrary() {
  const list = document.getElementById("library-list"), lib = state.library;
  list.replaceChildren();
  for (const entry of lib.programs) {
    const p = entry.program, tile = el("div", "program-tile");
    tile.dataset.program = entry.id;
    tile.classList.toggle("is-loaded", entry.id === lib.loaded);
    tile.classList.toggle("is-pending", entry.id === lib.pending);
    const b = el("button", "choose"); b.type = "button"; b.disabled = !state.canWrite;
    const rotations = p.count_limit;
    b.append(el("span", "name", p.name),
      el("span", "meta", `${t("lib.steps", { n: p.steps.length })} · ${formatNumber(rotations, 0, state.lang)} ${t("unit.rev")}`),
      el("span", "meta", versionText(entry)));
    b.addEventListener("click", () => choose(entry));
    tile.append(b);
    if (state.session.can_edit) {
      const e = el("button", "edit", "✎"); e.type = "button"; e.title = t("lib.edit"); e.setAttribute("aria-label", t("lib.edit") + " " + p.name);
      e.addEventListener("click", () => openEditor(entry));
      tile.append(e);
    }
    list.append(tile);
  }
}

async function choose(entry) {
  const r = await post("/api/programs/choose", { id: entry.id });
  toast(r.ok ? (r.outcome === "pending" ? "warn" : "ok") : "bad", resultText(r));
  if (r.ok && r.outcome === "loaded") location.hash = "program";
}

// -- the editor ---------------------------------------------------------------------------

const editor = { id: null, steps: [], description: "" };

function buildEditor() {
  document.getElementById("ed-add").addEventListener("click", () => {
    if (editor.steps.length < 16) editor.steps.push({ ...(editor.steps[editor.steps.length - 1] || { speed_kmh: 12, rotations: 100 }) });
    readSteps(); renderEditorSteps();
  });
  document.getElementById("ed-remove").addEventListener("click", () => {
    readSteps(); if (editor.steps.length > 1) editor.steps.pop(); renderEditorSteps();
  });
  document.getElementById("ed-cancel").addEventListener("click", () => { location.hash = "library"; });
  document.getElementById("ed-save").addEventListener("click", () => saveEdited(editor.id));
  document.getElementById("ed-copy").addEventListener("click", () => saveEdited(null));
  document.getElementById("lib-new").addEventListener("click", () => openEditor(null));
}

function openEditor(entry) {
  // a lab program is saved as its next version; a shipped one only as a copy under a new name
  const p = entry ? entry.program : { name: "", description: "", cycles: 1, count_limit: null, steps: [{ speed_kmh: 12, rotations: 100 }] };
  editor.id = entry && entry.source === "lab" ? entry.id : null;
  editor.steps = p.steps.map((s) => ({ ...s }));
  editor.description = p.description || "";
  const total = p.cycles * p.steps.reduce((a, s) => a + s.rotations, 0);
  document.getElementById("ed-name").value = entry && entry.source === "shipped" ? t("ed.copy_of", { name: p.name }) : p.name;
  document.getElementById("ed-cycles").value = String(p.cycles);
  document.getElementById("ed-count-limit").value = p.count_limit && p.count_limit !== total ? String(p.count_limit) : "";
  document.getElementById("ed-base").textContent = entry ? `${p.name}: ${versionText(entry)}` : t("lib.new");
  document.getElementById("ed-save").disabled = false;
  for (const e of document.querySelectorAll("#screen-editor .bad")) e.classList.remove("bad");
  renderEditorSteps();
  location.hash = "editor";
}

function renderEditorSteps() {
  const box = document.getElementById("ed-steps");
  box.replaceChildren();
  editor.steps.forEach((s, i) => {
    const cell = el("div", "ed-step"), sel = el("select"), rot = el("input");
    for (const kmh of state.panel.preset_speeds_kmh) {
      const o = el("option", "", `${formatNumber(kmh, 0, state.lang)} km/h`); o.value = String(kmh); sel.append(o);
    }
    sel.value = String(s.speed_kmh); sel.dataset.field = `steps.${i + 1}.speed_kmh`; sel.setAttribute("aria-label", t("ed.step_speed", { n: i + 1 }));
    rot.value = String(s.rotations); rot.inputMode = "numeric"; rot.autocomplete = "off";
    rot.dataset.field = `steps.${i + 1}.rotations`; rot.setAttribute("aria-label", t("ed.step_rotations", { n: i + 1 }));
    cell.append(el("span", "num", String(i + 1)), sel, rot);
    box.append(cell);
  });
}

function typedNumber(text) {
  // a whole number as typed; anything else goes to the server as typed, which names the field
  const p = parseTyped(text);
  return p.ok ? p.value : text;
}

function readSteps() {
  const cells = document.querySelectorAll("#ed-steps .ed-step");
  editor.steps = [...cells].map((c) => ({ speed_kmh: Number(c.querySelector("select").value), rotations: typedNumber(c.querySelector("input").value) }));
}

async function saveEdited(id) {
  readSteps();
  const limit = document.getElementById("ed-count-limit").value.trim();
  const program = {
    name: document.getElementById("ed-name").value, description: editor.description,
    cycles: typedNumber(document.getElementById("ed-cycles").value), count_limit: limit ? typedNumber(limit) : null,
    steps: editor.steps,
  };
  for (const e of document.querySelectorAll("#screen-editor .bad")) e.classList.remove("bad");
  const r = await post("/api/programs/save", { id, program });
  if (!r.ok) {
    for (const e of r.errors || []) {
      const field = document.querySelector(`#screen-editor [data-field="${e.field}"]`);
      if (field) field.classList.add("bad");
    }
    toast("bad", resultText(r));
    return;
  }
  toast(r.outcome === "pending" ? "warn" : "ok", resultText(r));
  location.hash = "library";
}
