"use strict";
document.getElementById("login").addEventListener("submit", async (ev) => {
  ev.preventDefault();
  const msg = document.getElementById("login-message");
  msg.textContent = "";
  const resp = await fetch("/login", {
    method: "POST",
    headers: {"Content-Type": "application/json"},
    body: JSON.stringify({user: document.getElementById("user").value,
                          password: document.getElementById("password").value}),
  });
  const body = await resp.json().catch(() => ({message: "unexpected reply"}));
  if (resp.ok) { window.location.href = "/hmi"; } else { msg.textContent = body.message; }
});
