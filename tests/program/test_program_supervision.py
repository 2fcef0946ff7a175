"""Network 30, the drive supervision (issue 23 item 3): a drive that stops by itself while the program
believes it runs raises the alarm and stop reason 7 within the bound; normal running never does."""
from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from job.run_cli import format_summary
from job.session import DriveOptions, Timing
from job.supervision_bench import CASES, detect_ms
from networks.actions import DRIVE_STOPS, parse_at

SPEEDS_KMH = (12, 18, 20, 25, 35, 40, 45)
READ_CYCLE, TRANSACTION_MS, CONFIRM_MS = 9, 26, 500
START = ("t=0.1s:press Init", "t=0.4s:press Program", "t=0.7s:press Start")


def bound_ms(cycle_ms: float) -> float:
    """docs/program.md: the read cycle, and one write that may come between (each read or write: a
    transaction and two cycles), then the 500 ms TON, then network 17's scan and the one that sees it."""
    return (READ_CYCLE + 1) * (TRANSACTION_MS + 2 * cycle_ms) + CONFIRM_MS + 2 * cycle_ms


@pytest.mark.parametrize("how", CASES)
def test_each_way_the_drive_stops_by_itself_is_caught_within_the_bound(how):
    got = detect_ms(how)
    # The watchdog: its trip is told once the line is back (the cut ends 0.5 s after the trip), plus
    # one Modbus_Master retry (RESP_TO, 1 s) at most.
    limit = bound_ms(10.0) + (1000 if how == "watchdog" else 0)
    assert got is not None and got <= limit, (how, got, limit)


@pytest.mark.parametrize("how, cause", [("trip", 1), ("local", 2), ("stop", 1)])
def test_the_alarm_the_stop_reason_and_the_summary_say_why(h, tags, how, cause):
    s = h.session(tags, "demo", actions=[parse_at(a, tags) for a in (*START, f"t=5s:drive {how}")],
                  timing=Timing(cycle_ms=10.0))
    s.run_for(7.0)
    summary = s.summary()
    assert s.cpu.read("Stop_Drive") and s.cpu.read("Drive_Stop_Cause") == cause and s.cpu.read("Stop_Reason") == 7
    assert not s.cpu.read("Program_Active") and not s.cpu.read("Motor_Fan")
    assert [x["reason"] for x in summary["stops"]] == ["drive stopped by itself"]
    assert summary["stops"][0]["cause"] == {1: "reads back stopped: a trip or a stop from elsewhere",
                                            2: "left bus mode: local control"}[cause]
    assert "drive stopped by itself (" in format_summary(summary)
    # The program's stop goes out once; a drive in local control refuses it (exception 01) and is not asked again.
    assert s.master.by_status.get(0x8381, 0) == (1 if how == "local" else 0)
    assert not s.cpu.read("Comm_Fault") and not s.cpu.read("Run_Commanded")
    s.cpu.queue_write("Init_Button", True)         # the technician: initialise, start again
    s.run_for(0.2)
    s.cpu.queue_write("Init_Button", False)
    s.run_for(0.5)
    s.cpu.queue_write("Start_Button", True)
    s.run_for(0.2)
    s.cpu.queue_write("Start_Button", False)
    s.run_for(3.0)
    assert not s.cpu.read("Stop_Drive") and s.cpu.read("Drive_Stop_Cause") == 0
    assert s.cpu.read("Program_Active") and s.drive.running


def test_a_read_back_from_before_the_run_does_not_count(h, tags):
    """Right after the run is acknowledged, the tags still hold what was read before it (stopped, 0 Hz):
    on a slow cycle with two lost replies that lasts well over the TON's 500 ms; no alarm. (The drive's
    watchdog is set above the retries here: at its default 1 s, one lost reply trips it, and that is a
    stop by itself that the supervision rightly reports.)"""
    s = h.session(tags, "demo", actions=[parse_at(a, tags) for a in START], timing=Timing(cycle_ms=50.0),
                  drive=DriveOptions(watchdog_ms=5000))
    while not s.cpu.read("Run_Commanded"):
        s.step()
    s.slave.faults.inject("no_reply", 2)           # the next read is answered at its last retry, 2 s on
    s.run_for(12.0)
    assert s.master.by_status.get(0x80C8, 0) == 0 and s.cpu.read("Drive_Output_Hz") > 10
    assert not s.observer.stops and s.cpu.read("Program_Active") and not s.cpu.read("Stop_Drive")


def _program(steps):
    from networks.program_file import TestProgram

    return TestProgram(name="p", steps=[{"speed_kmh": v, "rotations": n} for v, n in steps])


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(steps=st.lists(st.tuples(st.sampled_from(SPEEDS_KMH), st.integers(1, 4)), min_size=1, max_size=3),
       cycle_ms=st.sampled_from((10.0, 20.0)),
       stop=st.none() | st.tuples(st.sampled_from(DRIVE_STOPS), st.floats(1.0, 10.0)))
def test_no_false_alarm_through_ramps_and_steps_and_an_alarm_within_the_bound_on_a_stop(h, tags, steps, cycle_ms,
                                                                                      stop):
    """Random programs (speed steps up and down, each ramp 5 s per 50 Hz) and maybe one stop by itself at a
    random time: without it the program only ever stops at its count limit; with it, if the program
    believed the drum turned and nothing else stopped it first, the alarm and stop reason 7 come within
    the bound."""
    s = h.session(tags, _program(steps), actions=[parse_at(a, tags) for a in START], timing=Timing(cycle_ms=cycle_ms))
    at_s, believed, caught, end_s = (stop[1] if stop else None), None, None, 40.0
    while s.elapsed_s < end_s and not (s.completed and not s.cpu.read("Program_Active") and not stop):
        if stop and believed is None and s.elapsed_s >= at_s:
            believed = bool(s.cpu.read("Run_Commanded") and s.cpu.read("Program_Active"))
            at_s, end_s = s.elapsed_s, s.elapsed_s + bound_ms(cycle_ms) / 1000 + 0.1
            s.line.apply("drive", stop[0])
        s.step()
        if caught is None and s.cpu.read("Stop_Reason") == 7:
            caught = s.elapsed_s
    reasons = [x["reason"] for x in s.observer.stops]
    if stop is None or not believed:
        assert "drive stopped by itself" not in reasons, s.observer.stops
    elif all(x["t_s"] < at_s for x in s.observer.stops if x["reason"] != "drive stopped by itself"):
        assert caught is not None and (caught - at_s) * 1000 <= bound_ms(cycle_ms), (caught, at_s, s.observer.stops)


def test_the_drive_stop_actions_parse_from_the_command_line_and_yaml_and_refuse_a_real_drive(tmp_path, tags):
    from networks.actions import ActionError, ActionRunner, load_actions

    assert str(parse_at("t=5s:drive local", tags)) == "drive local"
    f = tmp_path / "a.yaml"
    f.write_text("actions:\n  - {at: 5s, drive: trip}\n")
    assert [(a.verb, a.target, a.at_ns) for a in load_actions(f, tags)] == [("drive", "trip", 5_000_000_000)]
    with pytest.raises(ActionError, match="'drive' takes one of trip, local, stop"):
        parse_at("t=5s:drive explode", tags)
    with pytest.raises(ActionError, match="needs the emulated drive"):
        ActionRunner(type("CPU", (), {"tags": tags})(), [parse_at("t=5s:drive stop", tags)], line=None)
