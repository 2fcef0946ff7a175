"""The panel in a real browser (Debian's Chromium via Playwright), at the touch panel's 800×480.

Most tests run the page against a toy bench on the real tag table (`panel_bench`), so
every value is under the test's control; the last one runs the real program on the
suspension model, as `camdrum hmi` does.
"""
from __future__ import annotations

import re

import pytest

from hmi.background import BackgroundServer
from hmi.hmi_config import DEFAULT_PATH, load_hmi_config
from hmi.panel_measure import log_in
from hmi.server import HmiServer, make_app
from hmi.users import UserStore
from tests.hmi.conftest import OPERATOR, VIEWER
from tests.hmi.panel_bench import panel_link
from tests.hmi.test_hmi_browser import browser, page, playwright_api, pytestmark  # noqa: F401  (shared fixtures)

expect = playwright_api.expect
SCREENS = ["overview", "root", "program", "library", "editor", "temperature", "cooling", "velocity", "trend", "alarms"]

OVERFLOW_JS = """() => {
  // everything drawn must lie inside the window, and no card may hide content below its edge
  const bad = [], W = innerWidth, H = innerHeight;
  if (document.documentElement.scrollHeight > H || document.documentElement.scrollWidth > W) bad.push("page scrolls");
  const scope = [document.getElementById("bar"), document.getElementById("status"), document.querySelector(".screen.current"),
                 document.getElementById("message-line")];
  for (const root of scope) for (const e of [root, ...root.querySelectorAll("*")]) {
    const r = e.getBoundingClientRect();
    const list = e.closest(".alarm-list, .library-list");   // the two lists that scroll inside their box
    if (!r.width || !r.height || list && e !== list) continue;
    if (r.left < -0.5 || r.top < -0.5 || r.right > W + 0.5 || r.bottom > H + 0.5)
      bad.push(`${e.tagName}.${e.className} ${e.dataset.tag || e.textContent.slice(0, 20)} outside: ${JSON.stringify(r)}`);
    if ((e.classList.contains("card") || e.classList.contains("screen")) && e.scrollHeight > e.clientHeight + 1)
      bad.push(`${e.className} content taller than its box`);
  }
  return bad;
}"""


@pytest.fixture
def panel(page):  # noqa: F811  (the imported fixture, by name)
    """A browser page the size of the touch panel."""
    page.set_viewport_size({"width": 800, "height": 480})
    return page


CUT_JS = """() => [...document.querySelectorAll("#steps li, #steps li span")]
  .filter((e) => e.scrollWidth > e.clientWidth + 1).map((e) => e.textContent)"""
"""Step texts cut off at their box's edge (the boxes hide what does not fit)."""


@pytest.fixture
def panel_hmi(users_file, tmp_path):
    def make(program: str = "demo", **values) -> HmiServer:
        link = panel_link(program)
        link.values.update(values)
        config = load_hmi_config(DEFAULT_PATH, {t.name for t in link.tags})
        return HmiServer(link, UserStore.load(users_file), config, tmp_path / "state")
    return make


def start_program(tab, url: str) -> None:
    tab.goto(url + "/hmi#root")
    tab.click('[data-tag="Init_Button"]')
    expect(tab.locator('.lamp[data-tag="Drive_Bus_Standby"]')).to_have_class(re.compile(r"\bon\b"))
    tab.click('[data-tag="Program_Button"]')
    tab.goto(url + "/hmi#program")
    tab.click('[data-tag="Start_Button"]')


def test_every_screen_fits_the_panel_and_scales_up_on_a_desktop(panel, panel_hmi):
    hmi = panel_hmi(Comm_Fault=True, Stop_Reason=2)
    with BackgroundServer(make_app(hmi)) as url:
        log_in(panel, url, OPERATOR)
        for sid in SCREENS:
            panel.goto(url + f"/hmi#{sid}")
            expect(panel.locator(f"#screen-{sid}")).to_be_visible()
            assert panel.evaluate(OVERFLOW_JS) == [], sid
        panel.set_viewport_size({"width": 1280, "height": 900})
        panel.goto(url + "/hmi#program")
        box = panel.locator("#panel").bounding_box()
        assert box["width"] == pytest.approx(1280, abs=1) and box["height"] == pytest.approx(768, abs=1)
        assert panel.evaluate(OVERFLOW_JS) == []


def test_program_screen_reads_like_the_bench(panel, panel_hmi):
    hmi = panel_hmi(Rotations_Since_Reset=12)
    with BackgroundServer(make_app(hmi)) as url:
        log_in(panel, url, OPERATOR)
        start_program(panel, url)
        expect(panel.locator("#toast")).to_have_class("ok")
        screen = panel.locator("#screen-program")
        expect(screen.locator(".program-name")).to_have_text("Demonstration, seven speeds")
        steps = screen.locator("#steps li")
        expect(steps).to_have_count(7)                                # only the program's own steps
        expect(screen.locator("#steps li.current")).to_have_attribute("data-step", "1")
        expect(screen.locator("#pass-now")).to_have_text("1")
        expect(screen.locator("#rotations-remaining")).to_have_text("35")   # 47 − 12
        assert panel.locator("#progress-bar").evaluate("e => e.style.width") == "25.5%"
        expect(screen.locator("#time-remaining")).to_have_text(re.compile(r"^\d+:\d\d:\d\d$"))
        expect(screen.locator("#wanted-kmh")).to_have_text("12,00 km/h")
        expect(screen.locator("#drum-hz-wanted")).to_have_text("1,000")
        expect(screen.locator("#drum-hz-reached")).to_have_text("1,000")
        expect(panel.locator("#run-state")).to_have_attribute("data-state", "running")
        start, stop = screen.locator(".push.start"), screen.locator(".push.stop")
        # grey by default (ISA-101): no colour on the normal Start; Stop dark and larger
        assert start.evaluate("e => getComputedStyle(e).backgroundColor") == "rgb(180, 183, 188)"
        assert stop.evaluate("e => getComputedStyle(e).backgroundColor") == "rgb(43, 46, 51)"
        a, b = start.bounding_box(), stop.bounding_box()
        assert b["width"] * b["height"] > 1.3 * a["width"] * a["height"]                           # stop dominates
        hmi.link.set("Step_Number", 3)
        expect(screen.locator("#steps li.current")).to_have_attribute("data-step", "3")
        expect(screen.locator("#steps li.done")).to_have_count(2)


def test_the_step_list_shows_every_step_whole(panel, panel_hmi, tmp_path):
    """The shipped programs and the longest one the step table holds, each with its last step running."""
    longest = tmp_path / "longest.yaml"
    longest.write_text("name: Sixteen steps\nsteps:\n" + "  - {speed_kmh: 45, rotations: 20000}\n" * 16)
    for program, steps in [("demo", 7), ("cyclic_multispeed", 7), (str(longest), 16)]:
        hmi = panel_hmi(program, Step_Number=steps, Cycle_Number=1, Program_Active=True)
        with BackgroundServer(make_app(hmi)) as url:
            panel.context.clear_cookies()                                       # a new HMI, the same state folder
            log_in(panel, url, OPERATOR)
            panel.goto(url + "/hmi#program")
            expect(panel.locator("#steps li")).to_have_count(steps)
            expect(panel.locator("#steps li.current")).to_have_attribute("data-step", str(steps))
            assert panel.evaluate(CUT_JS) == [], program
            assert panel.evaluate(OVERFLOW_JS) == [], program
            if steps == 16:
                expect(panel.locator("#steps li.current")).to_contain_text("20 000")


def test_every_button_answers_in_the_panels_language(panel, panel_hmi):
    hmi = panel_hmi()
    with BackgroundServer(make_app(hmi)) as url:
        log_in(panel, url, OPERATOR)
        toast = panel.locator("#toast")
        panel.goto(url + "/hmi#root")
        panel.click('[data-tag="Init_Button"]')
        expect(toast).to_have_class("ok")
        expect(toast).to_have_text("Initiering: Klart: PLC:n tog emot kommandot")
        panel.goto(url + "/hmi#program")
        hmi.link.values |= {"Comm_Fault": True, "Write_Request": True}    # a write stuck waiting for the bus
        panel.click('[data-tag="Stop_Button"]')
        expect(toast).to_have_class("warn", timeout=6000)
        expect(toast).to_have_text("Stopp: Ingen bekräftelse inom 2 s: ingen kontakt med frekvensomriktaren")
        hmi.link.values |= {"Comm_Fault": False, "Write_Request": False}
        shown = toast.bounding_box()
        for e in panel.locator('#screen-program [data-kind="value"], #screen-program .key, #screen-program button').all():
            box = e.bounding_box()                               # the message line lies under every value
            assert box["y"] + box["height"] <= shown["y"], e.inner_text()
        panel.click('[data-tag="Reset_Button"]', timeout=3000)
        expect(toast).to_have_class("ok")
    assert [a["outcome"] for a in hmi.audit.read()] == ["done", "unconfirmed", "done"]


def test_a_refused_start_says_so_in_red(panel, panel_hmi):
    hmi = panel_hmi(Stop_Temperature=True)
    with BackgroundServer(make_app(hmi)) as url:
        log_in(panel, url, OPERATOR)
        start_program(panel, url)
        toast = panel.locator("#toast")
        expect(toast).to_have_class("bad")
        expect(toast).to_contain_text("Vägrad av PLC:n: temperaturstopp står kvar")
    assert [a["outcome"] for a in hmi.audit.read() if a["tag"] == "Start_Button"] == ["refused"]


def test_lamps_and_codes_show_their_meaning(panel, panel_hmi):
    hmi = panel_hmi(Comm_Fault=True, Drive_Bus_Standby=True, Stop_Reason=2, Drive_Mode=3, Comm_Last_Status=0x80C8)
    with BackgroundServer(make_app(hmi)) as url:
        log_in(panel, url, OPERATOR)
        panel.goto(url + "/hmi#root")
        colour = "e => getComputedStyle(e).backgroundColor"
        expect(panel.locator('.lamp[data-tag="Comm_Fault"]')).to_have_class(re.compile(r"\bon\b"))
        assert panel.locator('.lamp[data-tag="Comm_Fault"]').evaluate(colour) == "rgb(200, 16, 46)"          # fault red
        assert panel.locator('.lamp[data-tag="Drive_Bus_Standby"]').evaluate(colour) == "rgb(43, 46, 51)"    # normal: dark grey
        assert panel.locator('.lamp[data-tag="Drive_Fault"]').evaluate(colour) == "rgba(0, 0, 0, 0)"         # off: a hollow ring
        expect(panel.locator('[data-tag="Drive_Mode"]')).to_have_text("Buss")
        expect(panel.locator('[data-tag="Comm_Last_Status"]')).to_have_text("16#80C8 inget svar i tid")
        panel.goto(url + "/hmi#program")
        expect(panel.locator('[data-tag="Stop_Reason"]')).to_have_text("Temperatur utanför intervall")
        panel.click("#lang")                                                   # the English switch
        expect(panel.locator('[data-tag="Stop_Reason"]')).to_have_text("Temperature out of its interval")
        expect(panel.locator('#nav a[data-screen="root"]')).to_have_text("Home")
        panel.reload()
        expect(panel.locator('#nav a[data-screen="root"]')).to_have_text("Home")   # the choice is kept
        panel.click("#info-button")
        expect(panel.locator("#info")).to_contain_text("The loaded test program")


def test_entry_pitfalls_are_refused_with_a_message(panel, panel_hmi):
    hmi = panel_hmi()
    with BackgroundServer(make_app(hmi)) as url:
        log_in(panel, url, OPERATOR)
        panel.goto(url + "/hmi#temperature")
        field = panel.locator('[data-entry="TC1_Lower"] input')
        ok = panel.locator('[data-entry="TC1_Lower"] button')
        toast = panel.locator("#toast")
        field.fill("1,000")
        ok.click()
        expect(toast).to_have_class("bad")
        expect(toast).to_contain_text("tvetydigt")
        field.fill("300")                                                      # above TC1_Upper = 80
        ok.click()
        expect(toast).to_contain_text("Undre gräns (300,0 °C) måste vara lägre än övre gräns (80,0 °C)")
        # past the panel's own check the server refuses too, and says why
        result = panel.evaluate("""() => send({type: "write", tag: "TC1_Lower", value: "300"})""")
        assert result["status"] == 422 and "must be below TC1_Upper = 80" in result["message"]
        result = panel.evaluate("""() => send({type: "write", tag: "TC1_Lower", value: "1,000"})""")
        assert result["status"] == 422 and "ambiguous" in result["message"]
        field.fill("12,5")
        ok.click()
        expect(panel.locator('[data-tag="TC1_Lower"]')).to_have_text("12,5")
        field.fill("\u22125")                                                   # the minus sign the panel shows
        ok.click()
        expect(panel.locator('[data-tag="TC1_Lower"]')).to_have_text("\u22125,0")
        panel.goto(url + "/hmi#velocity")
        heads = panel.locator(".presets-table thead th").all_inner_texts()
        assert len(heads) == len(set(heads)) and "Nuvarande värde" in heads   # no two columns alike
    assert hmi.link.read_all()["TC1_Lower"] == -5.0
    assert [a["result"] for a in hmi.audit.read()] == ["refused", "refused", "written", "written"]


def test_alarm_comes_is_acknowledged_and_goes(panel, panel_hmi):
    hmi = panel_hmi()
    with BackgroundServer(make_app(hmi)) as url:
        log_in(panel, url, OPERATOR)
        banner = panel.locator("#banner")
        expect(banner).to_have_class("none")
        hmi.link.set("Drive_Fault", True)
        expect(banner).to_have_class("fault blink")                           # unacknowledged fault: blinking
        expect(banner).to_contain_text("Fel: Fel i frekvensomriktaren")
        banner.click()                                                        # to the alarm view
        row = panel.locator('#alarm-table tr[data-alarm="drive_fault"]')
        expect(row.locator(".went")).to_have_text("står kvar")
        row.locator("button.ack").click()
        expect(row.locator(".acked")).to_contain_text(OPERATOR[0])
        expect(banner).to_have_class("fault")                                 # still active, no longer blinking
        hmi.link.set("Drive_Fault", False)
        expect(banner).to_have_class("none")                                  # gone and acknowledged: off the banner
        panel.click('.alarm-tools .tab[data-view="history"]')
        events = panel.locator("#alarm-table tbody tr td:last-child").all_inner_texts()
        assert events == ["gick", f"kvitterad av {OPERATOR[0]}", "kom"]
        hmi.link.set("Comm_Fault", True)                                      # one that goes before anyone acknowledges
        expect(banner).to_have_class("fault blink")
        hmi.link.set("Comm_Fault", False)
        expect(banner).to_have_class("fault blink gone")                      # stays until acknowledged
    acks = [a for a in hmi.audit.read() if "acknowledged" in a]
    assert [(a["user"], a["acknowledged"]) for a in acks] == [(OPERATOR[0], ["drive_fault"])]


def test_trend_has_fixed_scales_and_a_reading_cursor(panel, panel_hmi):
    hmi = panel_hmi()
    with BackgroundServer(make_app(hmi)) as url:
        log_in(panel, url, OPERATOR)
        panel.goto(url + "/hmi#trend")
        panel.wait_for_function("() => state.trendData.t.length > 5")
        assert panel.evaluate("() => state.plots[0].range") == {"°C": [0, 100], "km/h": [0, 50]}
        box = panel.locator("#trend").bounding_box()
        panel.mouse.move(box["x"] + box["width"] * 0.7, box["y"] + box["height"] / 2)
        expect(panel.locator("#trend-readout")).to_contain_text("T1 22,0 °C")
        expect(panel.locator("#trend-readout")).to_contain_text("Hastighet 0,00 km/h")
        expect(panel.locator("#trend-legend button").first).to_have_text("■ Hastighet")
        panel.click("#lang")                                                   # the legend follows the language
        expect(panel.locator("#trend-legend button").first).to_have_text("■ Speed")
        panel.click("#lang")
        panel.click('.zoom[data-unit="°C"] button[data-zoom="in"]')
        assert panel.evaluate("() => state.plots[0].range['°C']") == [25, 75]
        panel.click('.zoom[data-unit="°C"] button[data-zoom="reset"]')
        assert panel.evaluate("() => state.plots[0].range['°C']") == [0, 100]


def test_a_viewer_sees_everything_and_changes_nothing(panel, panel_hmi):
    hmi = panel_hmi()
    with BackgroundServer(make_app(hmi)) as url:
        panel.goto(url + "/hmi")
        assert panel.url == url + "/"                                          # not logged in: back to the login
        panel.fill("#user", VIEWER[0])
        panel.fill("#password", "wrong-password")
        panel.click("#login-button")
        expect(panel.locator("#login-message")).to_contain_text("wrong user name or password")
        log_in(panel, url, VIEWER)
        expect(panel.locator("#role")).to_have_text("betraktare")
        panel.goto(url + "/hmi#program")
        assert panel.locator('[data-tag="Start_Button"]').is_disabled()
        panel.goto(url + "/hmi#temperature")
        assert panel.locator('[data-entry="TC1_Lower"] input').is_hidden()
        # a viewer who enables the button in the panel still cannot write: the server refuses
        result = panel.evaluate("""() => send({type: "press", tag: "Start_Button"})""")
        assert result["ok"] is False and "read-only" in result["message"]
        result = panel.evaluate("""() => send({type: "write", tag: "Count_Limit", value: 99})""")
        assert result["ok"] is False
    assert hmi.link.read_all()["Program_Active"] is False and hmi.link.read_all()["Count_Limit"] == 47


@pytest.mark.slow
def test_the_live_session_runs_the_program_on_the_suspension_model(panel, users_file, tmp_path):
    """`camdrum hmi`'s own link: the program on the suspension model, the drive over a pty; started from the panel."""
    from drive_sim.plant.drum_plant import DrumPlant
    from hmi.server import _link, _parser

    program = tmp_path / "slow.yaml"   # one slow step: the model's speed tables build in a few seconds
    program.write_text("name: Slow test\nsteps:\n  - {speed_kmh: 12, rotations: 100}\n")
    link, _, _ = _link(_parser().parse_args(["--program", str(program)]), None)   # the command's defaults
    assert isinstance(link.session.plant, DrumPlant)
    config = load_hmi_config(DEFAULT_PATH, {t.name for t in link.tags})
    hmi = HmiServer(link, UserStore.load(users_file), config, tmp_path / "state")
    with BackgroundServer(make_app(hmi)) as url:
        log_in(panel, url, OPERATOR)
        start_program(panel, url)
        expect(panel.locator("#toast")).to_have_class("ok", timeout=10000)
        expect(panel.locator(".program-name").first).to_have_text("Slow test")
        speed = panel.locator('#screen-program [data-tag="Speed_Actual_kmh"]')
        panel.wait_for_function("el => parseFloat(el.textContent.replace(',', '.')) > 1.0", arg=speed.element_handle(),
                               timeout=15000)
        assert link.session.drive.output_hz > 1.0
    assert [a["tag"] for a in hmi.audit.read()] == ["Init_Button", "Program_Button", "Start_Button"]
