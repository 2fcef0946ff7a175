"""The replay in a real browser: Debian's Chromium driven by Playwright (the panel: test_hmi_panel.py).

Skipped, saying why, where Chromium or Playwright is missing (`.ci/run` installs both).
"""
from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from hmi.background import BackgroundServer
from hmi.replay import Replay
from hmi.replay_server import make_replay_app
from tests.hmi.bench_trace import record_bench_trace
from tests.hmi.conftest import HERE

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
        "--disable-component-update", "--disable-sync"]

playwright_api = pytest.importorskip("playwright.sync_api", reason="Playwright for Python is not installed")
pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(not Path(CHROMIUM).exists() and not shutil.which("chromium"),
                       reason="Debian's chromium is not installed (apt-get install chromium)"),
]


@pytest.fixture(scope="module")
def browser():
    with playwright_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=ARGS)
        yield b
        b.close()


@pytest.fixture
def page(browser):
    ctx = browser.new_context(viewport={"width": 1280, "height": 900})
    pg = ctx.new_page()
    pg.set_default_timeout(5000)
    yield pg
    ctx.close()


def test_replay_stepping_and_why(page, tmp_path):
    replay = Replay.load(record_bench_trace(tmp_path / "bench.jsonl", HERE / "fixture_tags.yaml"))
    with BackgroundServer(make_replay_app(replay, "bench.jsonl")) as url:
        page.goto(url + "/")
        playwright_api.expect(page.locator("#net-title")).to_have_text("Nätverk 21: Stop trigger: count limit reached")
        page.click("#next")
        playwright_api.expect(page.locator("#net-title")).to_contain_text("Nätverk 17")
        page.click("#next-scan")
        playwright_api.expect(page.locator("#where")).to_contain_text("scan 2")
        # TIA colours: a FALSE read is dashed blue, a TRUE one solid green
        playwright_api.expect(page.locator("#watch .bool.false").first).to_have_css("border-top-style", "dashed")
        page.fill("#bp-input", "Motor_Run == false")
        page.click("#bp-form button")
        page.click("#run")
        playwright_api.expect(page.locator("#bp-hit")).to_contain_text("Motor_Run == false")
        playwright_api.expect(page.locator("#net-title")).to_contain_text("Nätverk 22")
        row = page.locator('#writes tr[data-tag="Motor_Run"]')
        playwright_api.expect(row).to_have_class("changed")
        playwright_api.expect(row.locator(".bool.true")).to_have_css("border-top-style", "solid")
        page.fill("#why-tag", "Motor_Run")
        page.click("#why-form button")
        why = page.locator("#why")
        for text in ("N22 Run latch", "N17 Stop request", "N21 Stop trigger", "input image (%ID1000)"):
            playwright_api.expect(why).to_contain_text(text)
        page.fill("#bp-input", "Motor_Run is off")
        page.click("#bp-form button")
        playwright_api.expect(page.locator("#bp-error")).to_contain_text("expected a network number")
