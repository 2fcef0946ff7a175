"""The technician's day on the panel, in Chromium at 800 × 480: choose, edit, start, stop, read the state.

Against the real tag table on a toy bench (`panel_bench`), with real sessions for an
operator, an engineer and a viewer; sizes are measured on every screen
(`hmi.panel_measure`, the same code `camdrum bench hmi` reports from).
"""
from __future__ import annotations

import re

import pytest

from hmi.background import BackgroundServer
from hmi.hmi_config import DEFAULT_PATH, load_hmi_config
from hmi.panel_measure import SCREENS, log_in, measure_screens, select_and_start
from hmi.server import HmiServer, make_app
from hmi.users import UserStore
from tests.hmi.conftest import ENGINEER, OPERATOR, VIEWER
from tests.hmi.panel_bench import panel_link
from tests.hmi.test_hmi_browser import browser, page, playwright_api, pytestmark  # noqa: F401  (shared fixtures)
from tests.hmi.test_hmi_panel import OVERFLOW_JS

expect = playwright_api.expect

COLOURED_JS = """() => {
  // visible elements drawn in a saturated colour (text, background or border): ISA-101 keeps those for the abnormal
  const out = [], sat = (c) => { const m = c.match(/rgba?\\((\\d+), (\\d+), (\\d+)(?:, ([\\d.]+))?/);
    if (!m || m[4] === "0") return 0; const [r, g, b] = [m[1], m[2], m[3]].map(Number), hi = Math.max(r, g, b), lo = Math.min(r, g, b);
    return hi === 0 ? 0 : (hi - lo) / hi; };
  for (const root of [document.getElementById("bar"), document.getElementById("status"), document.querySelector(".screen.current")])
    for (const e of [root, ...root.querySelectorAll("*")]) {
      const r = e.getBoundingClientRect(), s = getComputedStyle(e);
      if (!r.width || !r.height || s.visibility === "hidden") continue;
      for (const c of [s.color, s.backgroundColor, s.borderTopColor]) if (sat(c) > 0.35) out.push(`${e.tagName}.${e.className} ${c}`);
    }
  return out;
}"""


@pytest.fixture
def panel(page):  # noqa: F811  (the imported fixture, by name)
    page.set_viewport_size({"width": 800, "height": 480})
    return page


@pytest.fixture
def bench(users_file, tmp_path):
    def make(ramp: float | None = None, **values) -> HmiServer:
        link = panel_link(ramp_kmh_per_scan=ramp)
        link.values |= {"Drive_Bus_Standby": True, "Program_Mode": True} | values
        config = load_hmi_config(DEFAULT_PATH, {t.name for t in link.tags})
        return HmiServer(link, UserStore.load(users_file), config, tmp_path / "state")
    return make


def test_every_screen_is_sized_for_the_touch_panel(panel, bench):
    """Targets ≥ 40 px high, text ≥ 16 px, key values ≥ 22 px, Start and Stopp larger, nothing scrolls."""
    hmi = bench(Stop_Temperature=True, Comm_Fault=True)         # alarms standing: their buttons are measured too
    with BackgroundServer(make_app(hmi)) as url:
        log_in(panel, url, ENGINEER)                             # the engineer sees every control there is
        m = measure_screens(panel, url)
        assert {x["screen"] for x in m["all"]["targets"]} == set(SCREENS)
        small = [x for x in m["all"]["targets"] if x["h"] < 40]
        assert small == [] and m["min_touch_target_px"] >= 40
        tiny = [x for x in m["all"]["fonts"] if x["px"] < 16]
        assert tiny == [] and m["min_font_px"] >= 16
        assert m["min_key_value_px"] >= 22
        for screen in SCREENS:
            panel.goto(f"{url}/hmi#{screen}")
            expect(panel.locator(f"#screen-{screen}")).to_be_visible()
            assert panel.evaluate(OVERFLOW_JS) == [], screen
        panel.goto(f"{url}/hmi#program")
        start, stop = panel.locator(".push.start").bounding_box(), panel.locator(".push.stop").bounding_box()
        nav = panel.locator("#nav a").first.bounding_box()
        assert start["height"] >= 1.5 * nav["height"] and stop["height"] > start["height"]


def test_choose_a_program_by_its_button_start_it_and_stop_it(panel, bench):
    hmi = bench(ramp=0.12)                    # about two seconds from 25 km/h to a stop
    with BackgroundServer(make_app(hmi)) as url:
        log_in(panel, url, OPERATOR)
        state = panel.locator("#run-state")
        expect(state).to_have_attribute("data-state", "stopped")
        panel.goto(url + "/hmi#program")                          # before any start: nothing counts down
        expect(panel.locator("#time-remaining")).to_have_text("–")
        expect(panel.locator("#wanted-kmh")).to_have_text("–")
        expect(panel.locator("#steps li.current")).to_have_count(0)
        expect(panel.locator(".edit")).to_have_count(0)          # an operator chooses, but cannot edit
        seconds = select_and_start(panel, url, "Front fork, customer", lambda: hmi.link.read_all()["Drive_Output_Hz"] > 0)
        assert seconds > 0
        expect(state).to_have_attribute("data-state", "running")
        expect(state).to_contain_text("Kör")
        expect(panel.locator("#screen-program .program-name")).to_have_text("Front fork, customer")
        expect(panel.locator("#steps li")).to_have_count(1)
        expect(panel.locator("#steps li.current")).to_have_attribute("data-step", "1")
        expect(panel.locator("#wanted-kmh")).to_have_text(re.compile(r"^24,\d\d km/h$"))
        expect(panel.locator("#time-remaining")).to_have_text(re.compile(r"^\d+:\d\d:\d\d$"))
        for screen in ("overview", "root", "program", "temperature"):   # running normally: nothing in colour
            panel.goto(f"{url}/hmi#{screen}")
            expect(panel.locator(f"#screen-{screen}")).to_be_visible()
            assert panel.evaluate(COLOURED_JS) == [], screen
        # the trend: clock-time labels at round steps, the thermometers' limits drawn as lines
        panel.goto(f"{url}/hmi#trend")
        panel.wait_for_function("() => (state.plots[0].timeLabels || []).length >= 1")
        assert all(re.fullmatch(r"\d\d:\d\d(:\d\d)?", x) for x in panel.evaluate("() => state.plots[0].timeLabels"))
        assert panel.evaluate("() => state.plots[0].limitLines") == [10, 80]
        panel.goto(url + "/hmi#library")                          # a change while the drum turns waits for the stop
        panel.locator(".program-tile", has_text="Demonstration").locator("button.choose").click()
        expect(panel.locator("#toast")).to_have_class("warn")
        expect(panel.locator("#toast")).to_contain_text("Väntar på stopp: Demonstration, seven speeds laddas")
        expect(panel.locator('.program-tile.is-pending')).to_contain_text("Demonstration")
        assert hmi.link.read_all()["Steps_In_Program"] == 1
        panel.goto(url + "/hmi#program")
        expect(panel.locator("#screen-program .pending-note")).to_be_visible()
        panel.click('[data-tag="Stop_Button"]')
        expect(state).to_have_attribute("data-state", "stopping")   # the run bit is off, the drum still turns
        expect(panel.locator("#steps li.current")).to_have_count(1)
        expect(state).to_have_attribute("data-state", "stopped", timeout=8000)
        expect(panel.locator("#steps li.current")).to_have_count(0)   # stopped: no step is "current"
        expect(panel.locator("#wanted-kmh")).to_have_text("–")
        expect(panel.locator("#time-remaining")).to_have_text("–")
        expect(panel.locator("#screen-program .program-name")).to_have_text("Demonstration, seven speeds")
        expect(panel.locator("#screen-program .pending-note")).to_be_hidden()
    assert hmi.link.read_all()["Steps_In_Program"] == 7
    chosen = [a["outcome"] for a in hmi.audit.read() if "program" in a]
    assert chosen == ["loaded", "pending"]


def test_the_engineer_edits_copies_and_saves_with_field_named_errors(panel, bench):
    hmi = bench()
    with BackgroundServer(make_app(hmi)) as url:
        log_in(panel, url, ENGINEER)
        panel.goto(url + "/hmi#library")
        panel.locator(".program-tile", has_text="Demonstration").locator("button.edit").click()
        expect(panel.locator("#screen-editor")).to_be_visible()
        expect(panel.locator("#ed-name")).to_have_value("Demonstration, seven speeds (kopia)")
        expect(panel.locator("#ed-steps .ed-step")).to_have_count(7)
        panel.fill('[data-field="steps.3.rotations"]', "0")
        panel.fill("#ed-count-limit", "2,5")
        panel.click("#ed-save")
        toast = panel.locator("#toast")
        expect(toast).to_have_class("bad")
        expect(toast).to_contain_text("Steg 3, varv: ett heltal 1 … 10 000 000")
        expect(toast).to_contain_text("Varvgräns: ett heltal")
        expect(panel.locator('[data-field="steps.3.rotations"]')).to_have_class(re.compile(r"\bbad\b"))
        expect(panel.locator("#ed-count-limit")).to_have_class(re.compile(r"\bbad\b"))
        panel.fill('[data-field="steps.3.rotations"]', "50")
        panel.fill("#ed-count-limit", "")
        panel.select_option('[data-field="steps.1.speed_kmh"]', "45")
        panel.click("#ed-remove")
        panel.fill("#ed-name", "Demo, lab")
        panel.click("#ed-save")
        expect(toast).to_have_class("ok")
        expect(toast).to_contain_text("Sparat: Demo, lab, version 1")
        tile = panel.locator(".program-tile", has_text="Demo, lab")
        expect(tile).to_contain_text("version 1, erik")
        tile.locator("button.edit").click()                      # a new version of the lab's own program
        panel.fill("#ed-cycles", "2")
        panel.click("#ed-save")
        expect(tile).to_contain_text("version 2, erik")
    saved = hmi.library.get("lab:demo-lab")
    assert [s.speed_kmh for s in saved.program.steps] == [45, 18, 20, 25, 35, 40]
    assert saved.program.steps[2].rotations == 50 and saved.program.cycles == 2 and saved.version == 2


def test_alarms_and_messages_say_what_and_where(panel, bench):
    hmi = bench()
    with BackgroundServer(make_app(hmi)) as url:
        log_in(panel, url, OPERATOR)
        panel.goto(url + "/hmi#temperature")
        field = panel.locator('[data-entry="TC1_Upper"] input')
        field.fill("1e9")
        panel.locator('[data-entry="TC1_Upper"] button').click()
        toast = panel.locator("#toast")
        expect(toast).to_contain_text("Övre gräns T1: ”1e9” är inget tal")
        expect(field).to_have_value("")                            # a refused entry is not left typed in
        field.fill("90")
        panel.locator('[data-entry="TC1_Upper"] button').click()
        expect(toast).to_have_text("Övre gräns T1: sparat 90,0 °C")
        # a temperature stop names the thermometer, its reading and its limit, and marks its row
        hmi.link.values |= {"TC2_Active": True, "TC2_C": 83.4, "Stop_Temperature": True}
        expect(panel.locator("#banner")).to_contain_text("Temperaturstopp: T2 83,4 °C över övre gräns 80,0 °C")
        expect(panel.locator('#temp-rows tr[data-tc="2"]')).to_have_class("tripped")
        expect(panel.locator("#run-state")).to_have_attribute("data-state", "fault")
        expect(panel.locator("#banner .shape")).to_have_text("1")          # priority 1: a red triangle
        assert panel.locator("#banner .shape").evaluate("e => getComputedStyle(e).clipPath").startswith("polygon")
        panel.goto(url + "/hmi#overview")
        expect(panel.locator('#ov-temps [data-tc="2"]')).to_have_class(re.compile(r"\babnormal-value\b"))
        expect(panel.locator('#ov-temps [data-gauge="tc2"]')).to_have_class(re.compile(r"\babnormal\b"))
        expect(panel.locator('#ov-temps [data-gauge="tc1"]')).not_to_have_class(re.compile(r"\babnormal\b"))
        upper = panel.locator('#ov-temps [data-gauge="tc2"] .mark.upper').evaluate("e => e.style.left")
        assert upper == "80%"                                      # the 80 °C limit on the 0-100 °C bar
        jump = panel.locator('#ov-alarms button[data-alarm="temperature_stop"]')
        expect(jump).to_contain_text("T2 83,4 °C")
        jump.click()
        expect(panel.locator("#screen-temperature")).to_be_visible()        # the jump to the source
        # a refused start stands while its cause does, then clears itself
        hmi.link.values |= {"Stop_Temperature": False, "TC2_C": 40.0, "Drive_Bus_Standby": False}
        hmi.link.set("Start_Refused", True)
        expect(panel.locator("#run-state")).to_have_attribute("data-state", "refused")
        panel.goto(url + "/hmi#alarms")
        went = panel.locator('#alarm-table tr[data-alarm="start_refused"] .went')
        expect(went).to_have_text("står kvar")
        hmi.link.set("Drive_Bus_Standby", True)                  # the cause is gone; Start_Refused still stands in the PLC
        expect(panel.locator("#run-state")).to_have_attribute("data-state", "stopped")
        expect(went).not_to_have_text("står kvar")
        assert hmi.link.read_all()["Start_Refused"] is True


def test_a_viewers_refusals_are_in_the_panels_language(panel, bench):
    hmi = bench()
    with BackgroundServer(make_app(hmi)) as url:
        log_in(panel, url, VIEWER)
        panel.goto(url + "/hmi#library")
        expect(panel.locator(".program-tile button.choose").first).to_be_disabled()
        result = panel.evaluate("""() => post("/api/programs/choose", {id: "shipped:demo"})""")
        assert result["say"]["sv"] == "lisa är betraktare och kan inte ändra något"
        result = panel.evaluate("""() => send({type: "press", tag: "Start_Button"}).then(resultText)""")
        assert result == "lisa är betraktare och kan inte ändra något"
