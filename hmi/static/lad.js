"use strict";
// Read-only program status of one network of the running PLC: the server draws it at the end of a cycle.
const $ = (id) => document.getElementById(id);
let current = Number(new URLSearchParams(location.search).get("n") || 22);

async function show() {
  const r = await fetch(`/api/lad?n=${current}`);
  if (r.status === 401) { location.href = "/"; return; }
  const body = await r.json().catch(() => ({ error: "unexpected reply" }));
  const select = $("network");
  if (body.networks && select.options.length === 0) {
    for (const [n, title] of body.networks) {
      const o = document.createElement("option"); o.value = n; o.textContent = `${n} ${title}`; select.append(o);
    }
    select.value = current;
  }
  $("error").textContent = body.error || "";
  if (!body.svg) return;
  const svg = new DOMParser().parseFromString(body.svg, "image/svg+xml").documentElement;
  $("lad").replaceChildren(document.importNode(svg, true));
  $("where").textContent = `scan ${body.scan} · ${body.mode}`;
}

$("network").addEventListener("change", (e) => { current = Number(e.target.value); history.replaceState(null, "", `?n=${current}`); show(); });
show();
setInterval(show, 1000);
