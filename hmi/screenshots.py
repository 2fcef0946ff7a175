"""Screenshots of the panel's screens and the replay into docs/img/hmi_*.png.

Runs the real program on the emulated drive and the suspension model in real time,
as `camdrum hmi` does, logs in as an operator, initialises the drive, selects program
control and starts the demo program, raises a drive fault on the alarm line, then
photographs every screen at the touch panel's 800×480 (and the program screen once
more at a desktop's 1280×768). The trace of that run is then opened in the replay,
stopped where the motor-casing fan came on, with the why-walk shown.

    python -m hmi.screenshots [--out docs/img] [--seconds 8]

Needs Playwright for Python and Debian's Chromium (/usr/bin/chromium).
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from hmi.background import BackgroundServer
from hmi.hmi_config import DEFAULT_PATH, load_hmi_config
from hmi.plc_link import SessionLink
from hmi.replay import Replay
from hmi.replay_server import make_replay_app
from hmi.server import HmiServer, make_app
from hmi.users import Role, UserStore, add_user

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
        "--disable-component-update", "--disable-sync"]
SCREENS = ["overview", "root", "program", "library", "temperature", "cooling", "velocity", "trend", "alarms"]
PANEL = {"width": 800, "height": 480}


def take(out: Path, seconds: float) -> list[Path]:
    from playwright.sync_api import sync_playwright

    from job.session import Wiring, build_session

    out.mkdir(parents=True, exist_ok=True)
    shots = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        add_user(tmp / "users.yaml", "olle", Role.engineer, "screenshot-pw")
        trace = tmp / "hmi-run.jsonl"
        session = build_session("demo", wiring=Wiring.PTY, actions=[], trace=str(trace))
        link = SessionLink(session, list(session.cpu.tags))
        config = load_hmi_config(DEFAULT_PATH, {t.name for t in link.tags})
        hmi = HmiServer(link, UserStore.load(tmp / "users.yaml"), config, tmp / "state")
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=ARGS)
            page = browser.new_page(viewport=PANEL)
            with BackgroundServer(make_app(hmi)) as url:
                page.goto(url + "/")
                page.fill("#user", "olle")
                page.fill("#password", "screenshot-pw")
                shots.append(out / "hmi_login.png")
                page.screenshot(path=shots[-1])
                page.click("#login-button")
                page.wait_for_url(url + "/hmi")
                page.wait_for_selector("#conn.on")
                page.goto(url + "/hmi#root")
                for tag in ("Init_Button", "Program_Button"):
                    page.click(f'[data-tag="{tag}"]')
                    time.sleep(0.8)
                page.goto(url + "/hmi#program")
                page.click('[data-tag="Start_Button"]')
                page.wait_for_selector("#toast.ok", timeout=10000)
                time.sleep(seconds)
                # a fault on the alarm line, standing and unacknowledged
                session.cpu.modify("Drive_Fault", True)   # as network 5 lights it when the drive refuses
                time.sleep(1.0)
                for sid in SCREENS:
                    page.goto(url + f"/hmi#{sid}")
                    time.sleep(0.6)
                    if sid == "trend":
                        box = page.locator("#trend").bounding_box()
                        page.mouse.move(box["x"] + box["width"] * 0.8, box["y"] + box["height"] * 0.5)
                        time.sleep(0.2)
                    shots.append(out / f"hmi_{sid}.png")
                    page.screenshot(path=shots[-1])
                page.set_viewport_size({"width": 1280, "height": 768})
                page.goto(url + "/hmi#program")
                time.sleep(0.6)
                shots.append(out / "hmi_program_desktop.png")
                page.screenshot(path=shots[-1])
            replay = Replay.load(trace)
            page.set_viewport_size({"width": 1280, "height": 860})
            with BackgroundServer(make_replay_app(replay, "hmi-run.jsonl")) as url:
                page.goto(url + "/")
                page.fill("#bp-input", "Motor_Fan == true")
                page.click("#bp-form button")
                page.click("#run")
                page.wait_for_selector("#bp-hit:has-text('Motor_Fan')")
                page.fill("#why-tag", "Motor_Fan")
                page.click("#why-form button")
                page.wait_for_selector("#why .node")
                shots.append(out / "hmi_replay.png")
                page.screenshot(path=shots[-1], full_page=True)
            browser.close()
    return shots


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m hmi.screenshots", description=__doc__.splitlines()[0])
    p.add_argument("--out", default="docs/img")
    p.add_argument("--seconds", type=float, default=8.0, help="how long the program runs before the pictures")
    args = p.parse_args(argv)
    for path in take(Path(args.out), args.seconds):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
