"""`camdrum bench hmi`: what the panel's other users feel while someone attacks the HMI.

Two attacks on a live server (loopback, a toy PLC in memory, real scrypt hashes):

- login_*: ten parallel wrong logins, each from its own loopback address and user name
  (the global back-off lifted, so every guess is really hashed), in `--cycles` windows
  that alternate with quiet ones, while a viewer's page takes the live pushes and an
  operator writes every 0.15 s. Figures: over the windows of each kind, the median of
  the viewer's largest gap between pushes (nominal 0.1 s) and of the operator's slowest
  write; the worst gap under attack; the guesses answered 401 (checked), 429
  (throttled) and 503 (busy). Alternating windows make the comparison fair on a
  machine whose load comes and goes.
- flood_*: for `--flood-seconds`, anonymous writes with 15 KB values, logins with
  15 KB user names and a viewer's websocket writing as fast as the server answers.
  Figures: requests sent, bytes the log files grew, refusals recorded in full and
  counted into `suppressed` records.

The tests in tests/hmi/test_hmi_attacks.py run the same scenarios and assert bounds.

And the panel itself, in Chromium at the touch panel's 800 × 480 (`hmi.panel_measure`), on the
real program with the emulated drive and the stand-in drum in real time: the smallest touch
target and the smallest text over every screen (`min_touch_target_px`, `min_font_px`), and
`program_select_to_running_s`, from pressing a program's button in the library, then Start,
until the emulated drive's output frequency rises (the drive's own state, not the PLC's).
"""
from __future__ import annotations

import argparse
import asyncio
import json
import statistics
import tempfile
from pathlib import Path

import aiohttp

from plc.bench import print_figures

PUSH_S = 0.1
BIG = 15_000


def client(address: str | None = None) -> aiohttp.ClientSession:
    """A browser-like client (it keeps the cookie of a server addressed by IP), from `address` if given."""
    connector = aiohttp.TCPConnector(local_addr=(address, 0), force_close=True) if address else None
    return aiohttp.ClientSession(connector=connector, cookie_jar=aiohttp.CookieJar(unsafe=True))


async def log_in(session: aiohttp.ClientSession, url: str, who: tuple[str, str]) -> str:
    """Log in; the session's CSRF token."""
    r = await session.post(url + "/login", json={"user": who[0], "password": who[1]}, headers={"Origin": url})
    if r.status != 200:
        raise RuntimeError(f"login of {who[0]} refused: {r.status} {await r.text()}")
    return (await (await session.get(url + "/api/session")).json())["csrf"]


async def login_attack(url: str, viewer: tuple[str, str], operator: tuple[str, str], write_tag: str,
                       cycles: int = 5, quiet_s: float = 0.6) -> dict:
    """Quiet and attacked windows in turn; per window the worst push gap and write round trip."""
    loop = asyncio.get_running_loop()
    async with client() as watcher, client() as writer:
        await log_in(watcher, url, viewer)
        csrf = await log_in(writer, url, operator)
        ws = await watcher.ws_connect(url + "/ws", headers={"Origin": url})
        await ws.receive(timeout=5)
        window: list = [None]      # (kind, index) of the window now running
        gaps: dict[tuple, float] = {}
        writes: dict[tuple, float] = {}
        done = asyncio.Event()

        def worst(table: dict, where, value: float) -> None:
            """A wait counts for the window it began in: a stall is seen only once it is over."""
            if where is not None:
                table[where] = max(table.get(where, 0.0), value)

        async def watch():
            last, where = loop.time(), window[0]
            while not done.is_set():
                await ws.receive(timeout=10)
                now = loop.time()
                worst(gaps, where, now - last)
                last, where = now, window[0]

        async def write():
            n = 0
            while not done.is_set():
                n += 1
                t0, where = loop.time(), window[0]
                r = await writer.post(url + "/api/write", json={"tag": write_tag, "value": n % 100},
                                      headers={"Origin": url, "X-CSRF-Token": csrf})
                if r.status != 200:
                    raise RuntimeError(f"the operator's write was refused: {await r.text()}")
                worst(writes, where, loop.time() - t0)
                await asyncio.sleep(0.15)

        async def guess(address: str, user: str) -> int:
            async with client(address) as s:
                r = await s.post(url + "/login", json={"user": user, "password": "wrong"}, headers={"Origin": url})
                return r.status

        tasks = [asyncio.create_task(watch()), asyncio.create_task(write())]
        statuses: list[int] = []
        for k in range(cycles):
            window[0] = ("quiet", k)
            await asyncio.sleep(quiet_s)
            window[0] = ("attack", k)    # ten at once, each from its own address and name
            statuses += await asyncio.gather(*[guess(f"127.0.{k}.{i + 10}", f"guess{k}_{i}") for i in range(10)])
        window[0] = None
        done.set()
        for t in tasks:
            t.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)
        await ws.close()

    def median(table: dict, kind: str) -> float:
        return round(statistics.median(v for (k, _), v in table.items() if k == kind), 3)
    return {"login_gap_quiet_s": median(gaps, "quiet"), "login_gap_attack_s": median(gaps, "attack"),
            "login_gap_attack_worst_s": round(max(v for (k, _), v in gaps.items() if k == "attack"), 3),
            "login_write_quiet_s": median(writes, "quiet"), "login_write_attack_s": median(writes, "attack"),
            "login_guesses": len(statuses), "login_checked_401": statuses.count(401),
            "login_throttled_429": statuses.count(429), "login_busy_503": statuses.count(503)}


async def log_flood(url: str, viewer: tuple[str, str], write_tag: str, seconds: float = 10.0) -> dict:
    """The flood; returns the requests sent by kind (the caller measures what the logs kept)."""
    loop = asyncio.get_running_loop()
    sent = {"write": 0, "ws": 0, "login": 0}
    async with client() as anon, client() as watcher, client() as names:
        await log_in(watcher, url, viewer)
        ws = await watcher.ws_connect(url + "/ws", headers={"Origin": url})
        await ws.receive(timeout=5)
        end = loop.time() + seconds
        body = json.dumps({"tag": write_tag, "value": "9" * BIG})

        async def anonymous_writes():      # 15 KB values, no session
            while loop.time() < end:
                await anon.post(url + "/api/write", data=body, headers={"Origin": url, "Content-Type": "application/json"})
                sent["write"] += 1

        async def long_names():            # 15 KB user names
            while loop.time() < end:
                await names.post(url + "/login", json={"user": "x" * BIG, "password": "p"}, headers={"Origin": url})
                sent["login"] += 1

        async def viewer_writes():         # a viewer's websocket, twenty at a time, as fast as answered
            while loop.time() < end:
                for _ in range(20):
                    await ws.send_str(json.dumps({"type": "write", "tag": write_tag, "value": "y" * 60,
                                                  "id": sent["ws"]}))
                    sent["ws"] += 1
                answered = 0
                while answered < 20:
                    answered += json.loads((await ws.receive(timeout=10)).data)["type"] == "result"

        await asyncio.gather(anonymous_writes(), long_names(), viewer_writes())
        await ws.close()
    return sent


def log_bytes(folder: Path) -> int:
    """Bytes in the log files of a state folder (rotated ones included)."""
    return sum(p.stat().st_size for p in Path(folder).glob("*.jsonl*"))


def tally(audit: list[dict]) -> tuple[int, int]:
    """Refusals recorded in full, and refusals only counted (`suppressed` records)."""
    return (sum(1 for a in audit if a.get("result") == "refused"),
            sum(a["count"] for a in audit if a.get("event") == "suppressed"))


def measure(cycles: int, flood_seconds: float) -> dict:
    from hmi.background import BackgroundServer
    from hmi.hmi_config import DEFAULT_PATH, load_hmi_config
    from hmi.plc_link import MemoryLink
    from hmi.server import HmiServer, make_app
    from hmi.users import Role, UserStore, add_user
    from networks.program import tags_path
    from plc.tags import TagTable

    viewer, operator = ("lab", "bench-viewer-pw"), ("olle", "bench-operator-pw")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        add_user(tmp / "users.yaml", viewer[0], Role.viewer, viewer[1])
        add_user(tmp / "users.yaml", operator[0], Role.operator, operator[1])
        tags = list(TagTable.load(tags_path()))
        config = load_hmi_config(DEFAULT_PATH, {t.name for t in tags})

        def server(state: str) -> HmiServer:
            return HmiServer(MemoryLink(tags), UserStore.load(tmp / "users.yaml"), config, tmp / state)

        target = server("login")
        target.limiter.global_max = 10**9
        with BackgroundServer(make_app(target)) as url:
            figures = asyncio.run(login_attack(url, viewer, operator, "Cooling_Limit", cycles=cycles))
        hmi = server("flood")
        before = log_bytes(hmi.state_dir)
        with BackgroundServer(make_app(hmi)) as url:
            sent = asyncio.run(log_flood(url, viewer, "Cooling_Limit", flood_seconds))
        recorded, counted = tally(hmi.audit.read())
        return figures | {"flood_s": flood_seconds, "flood_requests": sum(sent.values()),
                          "flood_log_bytes": log_bytes(hmi.state_dir) - before,
                          "flood_refusals_recorded": recorded, "flood_refusals_counted": counted}


def panel_figures(program_name: str = "Front fork, customer") -> dict:
    """The panel measured in Chromium at 800 × 480 against the live soft-PLC; None where no browser is installed."""
    import shutil

    from hmi import panel_measure
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        return {"panel_skipped": "Playwright for Python is not installed"}
    if not Path(panel_measure.CHROMIUM).exists() and not shutil.which("chromium"):
        return {"panel_skipped": "Debian's chromium is not installed (apt-get install chromium)"}
    from hmi.background import BackgroundServer
    from hmi.server import HmiServer, _link, _parser, make_app
    from hmi.users import Role, UserStore, add_user

    who = ("erik", "bench-engineer-pw")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        add_user(tmp / "users.yaml", who[0], Role.engineer, who[1])
        link, config, texts = _link(_parser().parse_args(["--plant", "standin", "--program", "demo"]), None)
        hmi = HmiServer(link, UserStore.load(tmp / "users.yaml"), config, tmp / "state", texts=texts)
        with BackgroundServer(make_app(hmi)) as url, sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=panel_measure.CHROMIUM, headless=True, args=panel_measure.ARGS)
            try:
                page = browser.new_page(viewport=panel_measure.PANEL)
                page.set_default_timeout(10_000)
                panel_measure.log_in(page, url, who)
                sizes = panel_measure.measure_screens(page, url)
                page.goto(url + "/hmi#root")       # initialise and program control first: not part of the figure
                for button, lamp in (("Init_Button", "Drive_Bus_Standby"), ("Program_Button", "Program_Mode")):
                    page.click(f'[data-tag="{button}"]')
                    page.wait_for_selector(f'.lamp[data-tag="{lamp}"].on')
                seconds = panel_measure.select_and_start(page, url, program_name, lambda: link.session.drive.output_hz > 0)
            finally:
                browser.close()
    return {"min_touch_target_px": sizes["min_touch_target_px"], "min_font_px": sizes["min_font_px"],
            "min_key_value_px": sizes["min_key_value_px"], "program_select_to_running_s": round(seconds, 3)}


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="camdrum bench hmi", description=__doc__.splitlines()[0])
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--cycles", type=int, default=5, help="attacked windows of the login attack")
    p.add_argument("--flood-seconds", type=float, default=10.0, help="length of the log flood [s]")
    p.add_argument("--no-panel", action="store_true", help="skip the panel's figures in the browser")
    args = p.parse_args(argv)
    figures = measure(args.cycles, args.flood_seconds)
    if not args.no_panel:
        figures |= panel_figures()
    print_figures(figures, args.json)
    return 0
