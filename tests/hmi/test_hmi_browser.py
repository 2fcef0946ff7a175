"""The HMI and the replay in a real browser: Debian's Chromium driven by Playwright.

Skipped, saying why, where Chromium or Playwright is missing (`.ci/run` installs both).
"""
from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from hmi.background import BackgroundServer
from hmi.replay import Replay
from hmi.replay_server import make_replay_app
from hmi.server import make_app
from tests.hmi.bench_trace import record_bench_trace
from tests.hmi.conftest import HERE, OPERATOR, VIEWER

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


def log_in(page, url: str, who: tuple[str, str]) -> None:
    page.goto(url + "/")
    page.fill("#user", who[0])
    page.fill("#password", who[1])
    page.click("#login-button")
    page.wait_for_url(url + "/hmi")
    page.wait_for_selector("#conn.on")


def test_login_and_role_denial(page, make_hmi):
    hmi = make_hmi()
    with BackgroundServer(make_app(hmi)) as url:
        page.goto(url + "/hmi")
        assert page.url == url + "/"                     # not logged in: back to the login page
        page.fill("#user", VIEWER[0])
        page.fill("#password", "wrong-password")
        page.click("#login-button")
        playwright_api.expect(page.locator("#login-message")).to_contain_text("wrong user name or password")
        log_in(page, url, VIEWER)
        playwright_api.expect(page.locator("#role")).to_have_text("viewer")
        page.goto(url + "/hmi#program")
        page.wait_for_selector("#conn.on")
        assert page.locator('[data-tag="Start_Button"] button').is_disabled()
        assert page.locator('[data-tag="Count_Limit"] input').is_disabled()
        # a viewer who enables the button in the page's DOM still cannot write: the server refuses
        result = page.evaluate("""() => send({type: "press", tag: "Start_Button"})""")
        assert result["ok"] is False and "read-only" in result["message"]
        result = page.evaluate("""() => send({type: "write", tag: "Count_Limit", value: 99})""")
        assert result["ok"] is False
    values = hmi.link.read_all()
    assert values["Motor_Run"] is False and values["Count_Limit"] == 0


def test_operator_press_reaches_the_plc_and_live_values_update(page, make_hmi):
    hmi = make_hmi()
    with BackgroundServer(make_app(hmi)) as url:
        log_in(page, url, OPERATOR)
        page.goto(url + "/hmi#program")
        lamp = page.locator('[data-tag="Motor_Run"]').first.locator(".lamp")
        assert "on" not in (lamp.get_attribute("class") or "")
        page.click('[data-tag="Start_Button"] button')
        playwright_api.expect(page.locator("#toast")).to_contain_text("Start_Button pressed")
        playwright_api.expect(lamp).to_have_class("lamp on")
        playwright_api.expect(page.locator('[data-tag="Speed_Kmh"] .value')).to_have_text("18.00")
        hmi.link.set("Temp_2", 61.25)                    # the plant warms up: the page follows
        playwright_api.expect(page.locator('[data-tag="Temp_2"]').first.locator(".value")).to_have_text("61.25")
    assert hmi.link.read_all()["Motor_Run"] is True
    assert [a["tag"] for a in hmi.audit.read()] == ["Start_Button"]


def test_refused_out_of_range_entry(page, make_hmi):
    hmi = make_hmi()
    with BackgroundServer(make_app(hmi)) as url:
        log_in(page, url, OPERATOR)
        page.goto(url + "/hmi#cooling")
        page.fill('[data-tag="Cooling_Limit"] input', "500")
        page.click('[data-tag="Cooling_Limit"] button.write')
        playwright_api.expect(page.locator("#toast")).to_contain_text("above the upper limit 120")
        playwright_api.expect(page.locator('[data-tag="Cooling_Limit"] .value')).to_have_text("0.00")
        page.fill('[data-tag="Cooling_Limit"] input', "45,5")
        page.click('[data-tag="Cooling_Limit"] button.write')
        playwright_api.expect(page.locator('[data-tag="Cooling_Limit"] .value')).to_have_text("45.50")
    assert [(a["result"], a.get("new")) for a in hmi.audit.read()] == [("refused", None), ("written", 45.5)]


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


def test_operator_press_reaches_the_real_program_and_the_emulated_drive(page, users_file, tmp_path):
    """The whole chain: page → websocket → queue_write → networks 16/3-5/2 → Modbus RTU over a pty → drive."""
    from hmi.hmi_config import DEFAULT_PATH, load_hmi_config
    from hmi.plc_link import SessionLink
    from hmi.server import HmiServer
    from hmi.users import UserStore
    from networks.main_job import build_session

    session = build_session("demo", realtime=True, actions=[])
    link = SessionLink(session, list(session.cpu.tags))
    config = load_hmi_config(DEFAULT_PATH, {t.name for t in link.tags})
    hmi = HmiServer(link, UserStore.load(users_file), config, tmp_path / "state")
    with BackgroundServer(make_app(hmi)) as url:
        log_in(page, url, OPERATOR)
        page.goto(url + "/hmi#root")
        bus = page.locator('[data-tag="Drive_Bus_Standby"] .lamp')
        assert "on" not in (bus.get_attribute("class") or "")
        page.click('[data-tag="Init_Button"] button')
        playwright_api.expect(bus).to_have_class("lamp on", timeout=10000)      # read back from the drive
        page.click('[data-tag="Program_Button"] button')
        playwright_api.expect(page.locator('[data-tag="Program_Mode"] .lamp')).to_have_class("lamp on")
        page.goto(url + "/hmi#program")
        page.click('[data-tag="Start_Button"] button')
        playwright_api.expect(page.locator('[data-tag="Program_Active"] .lamp')).to_have_class("lamp on")
        speed = page.locator('[data-tag="Speed_Actual_kmh"]').first.locator(".value")
        page.wait_for_function("el => parseFloat(el.textContent) > 1.0", arg=speed.element_handle(), timeout=15000)
        assert session.drive.output_hz > 1.0
    assert [a["tag"] for a in hmi.audit.read()] == ["Init_Button", "Program_Button", "Start_Button"]
