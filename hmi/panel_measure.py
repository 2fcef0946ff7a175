"""The panel measured in a real browser: touch targets and text sizes over every screen, and
how long it takes to choose a program and start it until the drive runs.

Shared by the browser tests (which assert the bounds) and `camdrum bench hmi` (which
prints the figures). Needs Playwright for Python and a Chromium (Debian's /usr/bin/chromium).
"""
from __future__ import annotations

import time
from typing import Any

SCREENS = ["overview", "root", "program", "library", "editor", "temperature", "cooling", "velocity", "trend", "alarms"]
PANEL = {"width": 800, "height": 480}
CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
        "--disable-component-update", "--disable-sync"]

SIZES_JS = """() => {
  // on the screen shown, with the bar, the state line and the message line: every visible control's
  // height, every visible text's font size, the key values' font size (in CSS px of the page)
  const roots = [document.getElementById("bar"), document.getElementById("status"), document.querySelector(".screen.current"),
                 document.getElementById("message-line")];
  const seen = (e) => { const r = e.getBoundingClientRect(), s = getComputedStyle(e);
    return r.width > 0 && r.height > 0 && s.visibility !== "hidden" && s.display !== "none"; };
  const targets = [], fonts = [], keys = [];
  for (const root of roots) for (const e of [root, ...root.querySelectorAll("*")]) {
    if (!seen(e)) continue;
    if (e.matches("button, a[href], input, select, [role=button]"))
      targets.push({ what: `${e.tagName}.${e.className} ${(e.textContent || e.getAttribute("aria-label") || "").trim().slice(0, 24)}`,
                     h: e.getBoundingClientRect().height });
    const text = [...e.childNodes].some((n) => n.nodeType === 3 && n.textContent.trim()) || (e.matches("input, select") && (e.value || e.placeholder));
    if (text) fonts.push({ what: `${e.tagName}.${e.className} ${e.textContent.trim().slice(0, 24)}`, px: parseFloat(getComputedStyle(e).fontSize) });
    if (e.matches(".key")) keys.push({ what: e.textContent.trim().slice(0, 24), px: parseFloat(getComputedStyle(e).fontSize) });
  }
  return { targets, fonts, keys };
}"""

CANVAS_FONT_JS = "() => Math.min(...state.plots.filter((p) => p.visible() && p.scale).map((p) => p.geometry().font), 1e9)"


def log_in(page, url: str, who: tuple[str, str]) -> None:
    page.goto(url + "/")
    page.fill("#user", who[0])
    page.fill("#password", who[1])
    page.click("#login-button")
    page.wait_for_url(url + "/hmi")
    page.wait_for_selector("#conn.on")


def measure_screens(page, url: str) -> dict[str, Any]:
    """Visit every screen at the page's size; the smallest target, font and key value, and where they are."""
    out: dict[str, Any] = {"targets": [], "fonts": [], "keys": []}
    for screen in SCREENS:
        page.goto(f"{url}/hmi#{screen}")
        page.wait_for_selector(f"#screen-{screen}.current")
        page.wait_for_timeout(150)             # a push or two: the library and the alarms are drawn
        sizes = page.evaluate(SIZES_JS)
        canvas = page.evaluate(CANVAS_FONT_JS)
        if canvas < 1e9:
            sizes["fonts"].append({"what": "trend canvas", "px": canvas})
        for kind in out:
            out[kind] += [x | {"screen": screen} for x in sizes[kind]]
    smallest = {k: min(v, key=lambda x: x.get("h", x.get("px"))) for k, v in out.items() if v}
    return {"min_touch_target_px": round(smallest["targets"]["h"], 1), "min_font_px": round(smallest["fonts"]["px"], 1),
            "min_key_value_px": round(smallest["keys"]["px"], 1), "smallest": smallest, "all": out}


def select_and_start(page, url: str, program_name: str, running, timeout_s: float = 20.0) -> float:
    """From the library: press the program's button, then Start; seconds until `running()` (the drive runs)."""
    page.goto(f"{url}/hmi#library")
    tile = page.locator(".program-tile", has_text=program_name).locator("button.choose")
    tile.wait_for()
    t0 = time.monotonic()
    tile.click()
    page.wait_for_selector("#screen-program.current")
    page.click('[data-tag="Start_Button"]')
    while not running():
        if time.monotonic() - t0 > timeout_s:
            raise TimeoutError(f"the drive did not run within {timeout_s:g} s of choosing {program_name!r}")
        time.sleep(0.01)
    return time.monotonic() - t0
