"""Scripted actions (`--at`, `--actions`): when they fire, what the scripted faults do, and bad input."""
from __future__ import annotations

import json

import pytest

from rig.profile import Role
from networks.actions import Action, ActionError, load_actions, parse_at
from job.run_cli import main


def fired(s, tag: str, until_s: float) -> float | None:
    """PLC time [s] of the first scan whose image shows `tag` TRUE, scanning up to `until_s`."""
    while s.elapsed_s < until_s:
        s.step()
        if s.cpu.read(tag):
            return s.elapsed_s - s.cpu.clock.cycle_ns / 1e9
    return None


def test_actions_fire_at_their_time_since_start_up_not_before(h, tags):
    s = h.session(tags, "demo", actions=[parse_at("t=0.5s:press Init", tags), parse_at("t=1.2s:press Program", tags)])
    s.start()
    assert fired(s, "Init_Button", 2) == pytest.approx(0.5, abs=0.021)
    assert fired(s, "Program_Button", 2) == pytest.approx(1.2, abs=0.021)
    assert [e["t_s"] for e in s.runner.log] == pytest.approx([0.5, 1.2], abs=0.021)


def test_a_press_is_released_after_200_ms(h, tags):
    s = h.session(tags, "demo", actions=[parse_at("t=0.2s:press Reset", tags)])
    s.start()
    held = []
    while s.elapsed_s < 1:
        s.step()
        held.append(s.cpu.read("Reset_Button"))
    assert sum(held) == 10  # 200 ms of 20 ms scans


@pytest.mark.parametrize("text,want", [
    ("t=5s:press Start", Action("press", "Start_Button", True, 5_000_000_000)),
    ("n=120:set Count_Limit=500", Action("set", "Count_Limit", 500, None, 120)),
    ("t=250ms:set TC1_Active=on", Action("set", "TC1_Active", True, 250_000_000)),
    ("t=40s:thermocouple TC1=65.5", Action("thermocouple", "TC1", 65.5, 40_000_000_000)),
    ("t=40s:thermocouple TC2=-12°C", Action("thermocouple", "TC2", -12.0, 40_000_000_000)),
    ("t=1min:break TC2 for 5s", Action("break", "TC2", None, 60_000_000_000, None, 5_000_000_000)),
    ("t=2s:restore TC2", Action("restore", "TC2", None, 2_000_000_000)),
    ("n=3:silence drive for 1.5s", Action("silence", "drive", None, None, 3, 1_500_000_000)),
    ("t=2s:cut cable", Action("cut", "cable", None, 2_000_000_000)),
    ("t=3s:restore cable", Action("restore", "cable", None, 3_000_000_000)),
])
def test_parse_at(tags, text, want):
    assert parse_at(text, tags) == want


@pytest.mark.parametrize("text,says", [
    ("t=1s:set TC1_Raw=300", "TC1_Raw is an input (%IW96)"),
    ("t=1s:set TC1_Raw=300", "use 'thermocouple TC1=<°C>' or 'break TC1'"),
    ("t=1s:set Program_Active=true", "read-only for the HMI"),
    ("t=1s:set Count_Limit=abc", "'abc' is not a whole number (the tag is DInt)"),
    ("t=1s:set Count_Limit=1e12", "is not a whole number"),
    ("t=1s:set Count_Limit=99999999999", "does not fit DInt"),
    ("t=1s:set TC1_Upper=9000", "outside its limits"),
    ("t=1s:set TC1_Active=maybe", "is not a Bool"),
    ("t=1s:set Count_Limit", "'set' needs <Tag>=<value>"),
    ("t=1s:press Nothing", "no tag 'Nothing'"),
    ("t=1s:press Count_Limit", "not a button"),
    ("t=1s:thermocouple TC5=20", "'TC5' is not a thermocouple"),
    ("t=1s:thermocouple TC1=hot", "is not a number"),
    ("t=1s:thermocouple TC1=4000", "does not fit the SM 1231's INT"),
    ("t=1s:break drive", "'drive' is not a thermocouple"),
    ("t=1s:restore plant", "cannot restore 'plant'"),
    ("t=1s:silence cable", "'silence' takes 'drive'"),
    ("t=1s:cut drive", "'cut' takes 'cable'"),
    ("t=1s:press Start for 2s", "'for' applies to"),
    ("t=1s:cut cable for ever", "'ever' is not a time"),
    ("t=soon:press Start", "'soon' is not a time"),
    ("t=1s:explode drum", "no action 'explode'"),
    ("whenever:press Start", "expected 't=<time>:<what>'"),
])
def test_bad_actions_say_what_is_wrong(tags, text, says):
    with pytest.raises(ActionError) as e:
        parse_at(text, tags)
    assert says in str(e.value) and str(e.value).startswith(f"--at {text!r}")


def test_bad_actions_from_the_command_line_exit_2_without_a_traceback(capsys):
    for text in ("t=1s:set TC1_Raw=300", "t=1s:thermocouple TC9=3", "t=1s:set Count_Limit=1e12"):
        assert main(["-q", "--no-trace", "--plant", "standin", "--at", text]) == 2
        err = capsys.readouterr().err
        assert err.startswith("camdrum run: --at") and "Traceback" not in err


def test_actions_file_with_faults_and_errors_naming_the_line(tmp_path, tags):
    good = tmp_path / "a.yaml"
    good.write_text("actions:\n"
                    "  - {at: 1s, thermocouple: {TC1: 65, TC3: 20.5}}\n"
                    "  - {at: 2s, break: TC2, for: 500ms}\n"
                    "  - {at_count: 4, silence: drive}\n"
                    "  - {at: 9s, cut: cable, for: 1}\n")
    assert load_actions(good, tags) == [
        Action("thermocouple", "TC1", 65.0, 1_000_000_000), Action("thermocouple", "TC3", 20.5, 1_000_000_000),
        Action("break", "TC2", None, 2_000_000_000, None, 500_000_000), Action("silence", "drive", None, None, 4),
        Action("cut", "cable", None, 9_000_000_000, None, 1_000_000_000)]
    cases = [("  - {at: 1s, set: {TC1_Raw: 3}}\n", ":2: field actions.0.set.TC1_Raw: TC1_Raw is an input"),
             ("  - {at: 1s}\n", ":2: field actions.0: give exactly one of press, set"),
             ("  - {at: 1s, cut: cable, silence: drive}\n", ":2: field actions.0: give exactly one of"),
             ("  - {at: 1s, break: TC7}\n", ":2: field actions.0.break: 'TC7' is not a thermocouple"),
             ("  - {at: 1s, press: Start, for: 2s}\n", "'for' applies to"),
             ("  - {at: 1s, cut: cable, for: soon}\n", ":2: field actions.0: 'soon' is not a time")]
    for body, says in cases:
        bad = tmp_path / "b.yaml"
        bad.write_text("actions:\n" + body)
        with pytest.raises(ActionError) as e:
            load_actions(bad, tags)
        assert str(e.value).startswith(str(bad)) and says in str(e.value), (body, str(e.value))


def test_thermocouple_and_broken_wire_reach_the_input_image(h, tags):
    acts = [parse_at(a, tags) for a in ("t=0.2s:thermocouple TC1=65.5", "t=0.2s:break TC2 for 0.4s",
                                        "t=1s:restore TC1", "t=0.2s:thermocouple TC4=-30")]
    s = h.session(tags, "demo", actions=acts)
    s.start()
    s.run_for(0.3)
    assert [s.cpu.read(f"TC{n}_Raw") for n in (1, 2, 4)] == [655, 32767, -300]
    assert s.cpu.read("TC1_C") == pytest.approx(65.5) and s.cpu.read("TC2_Fault")
    s.run_for(0.4)
    assert not s.cpu.read("TC2_Fault") and s.cpu.read("TC2_Raw") == round(s.plant.temps_c[1] * 10)
    s.run_for(0.5)
    assert s.cpu.read("TC1_Raw") == round(s.plant.temps_c[0] * 10) and s.cpu.read("TC4_Raw") == -300


def test_a_scripted_over_temperature_stops_the_program(tmp_path):
    out = tmp_path / "s.json"
    code = main(["-q", "--no-trace", "--plant", "standin", "--timeout", "8", "--json", str(out),
                 "--at", "t=0.1s:set TC1_Active=true", "--at", "t=0.1s:press Init", "--at", "t=0.4s:press Program",
                 "--at", "t=0.7s:press Start", "--at", "t=3s:thermocouple TC1=95"])
    summary = json.loads(out.read_text())
    assert code == 1 and [x["reason"] for x in summary["stops"]] == ["temperature"]
    assert summary["stops"][0]["t_s"] == pytest.approx(3.0, abs=0.05)
    assert "thermocouple TC1=95.0 °C" in [a["action"] for a in summary["actions"]]


def test_a_silent_drive_still_hears_requests_a_cut_cable_carries_none(h, tags):
    """Both end in 16#80C8 and a comm-loss stop; only through a cut cable does the drive hear nothing."""
    s = h.session(tags, h.program((35, 500)), actions=[
        parse_at(a, tags) for a in ("t=0.1s:press Init", "t=0.4s:press Program", "t=0.7s:press Start",
                                    "t=3s:silence drive for 4s", "t=9s:press Init", "t=9.5s:press Start",
                                    "t=12s:cut cable for 4s")])
    cpu, drive = s.cpu, s.drive
    s.start()
    s.run_for(2.5)
    assert drive.running
    heard = []
    while s.elapsed_s < 7:
        s.step()
        heard.append(drive.last_request_ns)
    assert heard[-1] > 5e9  # requests still reached the drive, silent since 3 s
    assert s.line.lost["silent"] >= 3 and s.line.lost["cut"] == 0
    assert cpu.read("Comm_Fault") and s.observer.stops[-1]["reason"] == "comm loss" and not drive.running
    s.run_for(4)  # answers again; initialised and started again
    assert drive.running and not cpu.read("Comm_Fault")
    s.run_for(1.05)  # the cable was cut at 12 s
    at_cut = drive.last_request_ns
    s.run_for(2.5)
    assert drive.last_request_ns == at_cut <= 12e9 and s.line.lost["cut"] >= 2
    assert not drive.running and drive.fault_code == drive.profile.fault_codes.comm_loss  # its watchdog
    s.run_for(1.2)  # three attempts of 1 s each: 16#80C8
    assert cpu.read("Comm_Fault") and [x["reason"] for x in s.observer.stops] == ["comm loss", "comm loss"]
    s.run_for(2)
    assert not s.line.cut and not cpu.read("Comm_Fault") and drive.last_request_ns > 16e9


def test_faults_on_the_drive_need_the_emulated_drive(h, tags):
    from networks.actions import ActionRunner

    s = h.session(tags, "demo")
    for text in ("t=1s:cut cable", "t=1s:silence drive", "t=1s:restore drive"):
        with pytest.raises(ActionError, match="needs the emulated drive"):
            ActionRunner(s.cpu, [parse_at(text, tags)], thermocouples={}, line=None)


def test_a_latched_fault_is_reset_before_the_start_whatever_the_timing(h, tags):
    """Issue 11 item 2, virtual time: all three buttons in one scan, the drive's watchdog fault latched."""
    s = h.session(tags, h.program((25, 50)), actions=[
        parse_at(a, tags) for a in ("t=0.1s:press Init", "t=0.1s:press Program", "t=0.1s:press Start")])
    profile = s.drive.profile
    s.drive.fault_code = profile.fault_codes.comm_loss
    writes = []
    handle = s.port.link._handle

    def tap(frame, now_ns):
        if frame[1] == 6:
            writes.append(int.from_bytes(frame[2:4], "big"))
        return handle(frame, now_ns)

    s.port.link._handle = tap
    s.run_for(2)
    base = profile.base_address
    assert writes[:4] == [base(profile.field(r)) for r in (Role.mode, Role.fault_reset, Role.preset_select,
                                                            Role.command)]
    assert s.drive.running and s.drive.fault_code == 0
    assert not s.cpu.read("Drive_Fault") and not s.observer.refusals


@pytest.mark.parametrize("n", [1, 3])
def test_a_count_action_fires_in_the_first_scan_after_hsc1_reaches_n(h, tags, n):
    """Issue 23, item 6: `n=N` is applied before the scan that follows the first image with HSC1_Count >= N.

    The runner sees the count the last scan's input image read (the I/O driver's HSC); a write it
    queues lands in the next scan. One revolution late (`>` for `>=`) shows as a count of N + 1.
    """
    s = h.session(tags, h.program((12, 50)), actions=[parse_at(f"n={n}:set Count_Limit=777", tags)])
    h.start_program(s)
    counts = []                                   # HSC1_Count as each scan's program saw it
    while s.cpu.read("Count_Limit") != 777:
        assert s.elapsed_s < 30, f"n={n} never fired; counts reached {counts[-1:]}"
        seen_before = s.io.hsc.count
        s.step()
        counts.append(s.cpu.read("HSC1_Count"))
    fired_scan = len(counts) - 1
    assert seen_before == n == counts[fired_scan - 1], counts[-3:]
    assert counts.index(n) == fired_scan - 1      # the first scan whose count reached N is the one before
    assert s.runner.log[-1]["action"] == "set Count_Limit=777"
    assert s.runner.log[-1]["t_s"] == pytest.approx(s.elapsed_s - s.cpu.clock.cycle_ns / 1e9)
