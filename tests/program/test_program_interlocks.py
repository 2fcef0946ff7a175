"""Interlock properties of the program, in virtual time, under random HMI actions,
temperatures and comm faults.

Stop bound (stated in docs/program.md): a stop trigger raised in scan k is on
the drive's terminals within STOP_BOUND_SCANS scans plus two transactions on the
wire: one scan to load the stop (network 16), one for network 3 to fire REQ,
one for network 2 to send it, waiting at most for the one transaction already
in flight, and the stop frame itself.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import pytest
from hypothesis import event as note_event, given, settings, strategies as st

from rig.profile import Role
from job.session import Timing
from plc.rtu_line import LineFormat


CYCLE_MS = 20.0
CYCLE_NS = int(CYCLE_MS * 1e6)
LINE = LineFormat(9600)
LONGEST_TX_NS = LINE.transaction_ns(8, 9)  # a two-register read: the longest the cycle does
STOP_BOUND_SCANS = 4
STOP_BOUND_NS = STOP_BOUND_SCANS * CYCLE_NS + 2 * LONGEST_TX_NS + CYCLE_NS
"""4 scans + 2 transactions + one cycle of phase: 4*20 + 2*25 + 20 = 150 ms at 9600 Bd and 20 ms cycles."""
RESP_TO_NS = 1_000_000_000 + 8 * LINE.char_ns
"""One attempt: the request on the wire and RESP_TO of silence before the master gives up on it."""
NO_RESPONSE_NS = 3 * RESP_TO_NS
"""(RETRIES + 1) x RESP_TO plus the request on the wire: when 16#80C8 comes at the latest."""
RUN_PULSE_NS = 500_000_000
"""Network 22's pulse (thesis §3.5): the only window in which a start may set the active bit."""
HYSTERESIS_C = 1.0
"""Network 26 arms a thermometer at lower + 1 °C (thesis §3.2)."""


@dataclass
class Wire:
    """What reached the drive: command writes with their arrival times."""

    command_address: int
    run_value: int
    stop_value: int
    runs: list[int] = field(default_factory=list)
    stops: list[int] = field(default_factory=list)
    arrivals: list[int] = field(default_factory=list)

    def wrap(self, handle):
        def handle_frame(frame: bytes, now_ns: int):
            self.arrivals.append(now_ns)
            if frame[1] == 6 and int.from_bytes(frame[2:4], "big") == self.command_address:
                value = int.from_bytes(frame[4:6], "big")
                (self.runs if value == self.run_value else self.stops).append(now_ns)
            return handle(frame, now_ns)
        return handle_frame


def instrumented(h, tags, prog):
    s = h.session(tags, prog, timing=Timing(cycle_ms=CYCLE_MS, plant_step_ms=CYCLE_MS))
    profile = s.drive.profile
    cmd = profile.field(Role.command)
    wire = Wire(profile.base_address(cmd), profile.command.run_input, profile.command.stop)
    s.port.link._handle = wire.wrap(s.port.link._handle)
    return s, wire


EVENTS = st.one_of(
    st.tuples(st.just("press"), st.sampled_from(["Start_Button", "Stop_Button", "Reset_Button",
                                                 "Init_Button", "Test_Air", "Test_Fan"])),
    st.tuples(st.just("temp"), st.integers(0, 3), st.floats(0, 120)),
    st.tuples(st.just("wire_break"), st.integers(0, 3)),
    st.tuples(st.just("restore"), st.integers(0, 3)),
    st.tuples(st.just("active"), st.integers(0, 3), st.booleans()),
    st.tuples(st.just("cooling"), st.booleans(), st.booleans(), st.floats(20, 60)),
    st.tuples(st.just("offline"), st.floats(0.2, 4.5)),
    st.tuples(st.just("restart_near_limit"), st.integers(1, 2)),
)
SCENARIO = st.lists(st.tuples(st.floats(0.05, 3.0), EVENTS), min_size=3, max_size=8)


class Armed:
    """The test's own record of which thermometers are armed (thesis §3.2), kept from the raw inputs."""

    def __init__(self) -> None:
        self.armed = [False] * 4

    def alarm(self, cpu) -> bool:
        """Update from this scan's inputs; True if an active, armed thermometer reads outside its interval."""
        alarm = False
        for n in range(4):
            raw, tag = cpu.read(f"TC{n + 1}_Raw"), f"TC{n + 1}"
            if not cpu.read(f"{tag}_Active"):
                self.armed[n] = False
                continue
            if not -2700 <= raw <= 13720:
                continue
            t = raw / 10
            if t >= cpu.read(f"{tag}_Lower") + HYSTERESIS_C:
                self.armed[n] = True
            assert cpu.read(f"{tag}_Interval") == self.armed[n]
            alarm |= self.armed[n] and not cpu.read(f"{tag}_Lower") <= t <= cpu.read(f"{tag}_Upper")
        return alarm


@settings(max_examples=40, deadline=None)
@given(scenario=SCENARIO)
def test_interlocks_under_random_actions(h, tags, scenario):
    s, wire = instrumented(h, tags, h.program((45, 10), (25, 5)))  # the count limit falls in most runs
    cpu, plant, link = s.cpu, s.plant, s.port.link
    for n in range(1, 5):
        cpu.queue_write(f"TC{n}_Upper", 60.0)
        cpu.queue_write(f"TC{n}_Active", n <= 2)  # two thermometers watching from the start
    h.start_program(s)

    offline_until = 0
    offline_windows: list[tuple[int, int]] = []
    trigger_times: list[int] = []
    alarm_since: int | None = None
    stop_count = cpu.read("Stop_Count")
    last_start_press: tuple[int, bool, int] | None = None
    seen: set[str] = set()
    armed = Armed()
    presses: list[int] = []          # when Start was pressed
    stops_at: list[int] = []         # when a stop trigger rose
    was_active = cpu.read("Program_Active")

    def offline_near(t0: int, t1: int) -> bool:
        # An attempt sent while the cable was out still waits out its RESP_TO after the cable is back,
        # and a stop queues behind it: one attempt plus one transaction after the outage.
        return any(a <= t1 + NO_RESPONSE_NS and b + RESP_TO_NS + LONGEST_TX_NS >= t0 for a, b in offline_windows)

    def scan():
        nonlocal alarm_since, stop_count, offline_until, was_active
        if offline_until and cpu.now_ns >= offline_until:
            link.offline, offline_until = False, 0
        s.step()
        now = cpu.now_ns - CYCLE_NS  # the scan that just ran started here
        # (5) one request at a time: InProcessLink refuses a second submit, which would STOP the CPU.
        assert cpu.mode == "RUN", cpu.stop_reason
        # (8) only a start makes the program active, within its 500 ms pulse and with no stop since the press:
        # a stop is never undone by the pulse (no "count limit" stops flickering inside it).
        active = cpu.read("Program_Active")
        if active and not was_active:
            seen.add("program active")
            assert presses and now - presses[-1] < RUN_PULSE_NS, (now, presses[-3:])
            assert not any(presses[-1] < t <= now for t in stops_at), (presses[-1], stops_at[-3:])
        was_active = active
        # (9) the motor-casing fan runs only with the program (one scan of slack: N15 drops the bit, N17 the fan).
        if cpu.read("Motor_Casing_Fan") and not cpu.read("Manual_Mode"):
            assert active or cpu.read("Stop_Comm") or cpu.read("Comm_Fault"), now
        # (6) air and fan together only through the test buttons.
        if cpu.read("Air_Valve") and cpu.read("Fan_Outlet"):
            assert cpu.read("Test_Air") or cpu.read("Test_Fan")
        # (1) record each stop trigger; (7) comm loss leaves nothing running on the PLC.
        if cpu.read("Stop_Count") != stop_count:
            stop_count = cpu.read("Stop_Count")
            trigger_times.append(now)
            stops_at.append(now - CYCLE_NS)  # N17 counts it in the scan after the trigger rose
            seen.add(f"stop: {cpu.read('Stop_Reason')}")
        if cpu.read("Comm_Fault"):
            seen.add("comm fault")
            assert not cpu.read("Program_Active")
        # (2) never commanded to run while an armed thermometer is out of range, beyond the stop bound.
        if armed.alarm(cpu):
            seen.add("temperature alarm")
            alarm_since = now if alarm_since is None else alarm_since
            if not offline_near(alarm_since, now) and now - alarm_since > STOP_BOUND_NS:
                assert not any(alarm_since + STOP_BOUND_NS < t <= now for t in wire.runs)
                assert not s.drive.running or cpu.read("Stop_Count") > 0 and wire.stops[-1] >= alarm_since
                assert not cpu.read("Program_Active")
        else:
            alarm_since = None

    def run_for(seconds: float):
        end = cpu.now_ns + int(seconds * 1e9)
        while cpu.now_ns < end:
            scan()

    for gap, event in scenario:
        run_for(gap)
        kind = event[0]
        if kind == "press":
            if event[1] == "Start_Button":
                last_start_press = (cpu.now_ns, cpu.read("Count_Limit_Reached"), cpu.read("Rotations_Since_Reset"))
                presses.append(cpu.now_ns)
            cpu.queue_write(event[1], True)
            run_for(0.1)
            cpu.queue_write(event[1], False)
            scan()
            if event[1] == "Start_Button" and not cpu.read("Start_Refused") and cpu.read("Program_Mode"):
                # (3) network 20's rule: a start resets the count only if the limit had been reached.
                _, reached, before = last_start_press
                if reached:
                    assert cpu.read("Rotations_Since_Reset") < before or before == 0
                else:
                    assert cpu.read("Rotations_Since_Reset") >= before
        elif kind == "temp":
            plant.broken.discard(event[1])
            plant.override_c[event[1]] = event[2]
        elif kind == "wire_break":
            plant.broken.add(event[1])
        elif kind == "restore":
            plant.broken.discard(event[1])
            plant.override_c.pop(event[1], None)
        elif kind == "active":
            cpu.queue_write(f"TC{event[1] + 1}_Active", event[2])
        elif kind == "cooling":
            cpu.queue_write("Cooling_On", event[1])
            cpu.queue_write("Cooling_Method", event[2])
            cpu.queue_write("Cooling_Limit", event[3])
        elif kind == "restart_near_limit":
            # Stop a few rotations short of the limit and start again at once: the limit falls inside the pulse.
            end = cpu.now_ns + 3_000_000_000
            while cpu.read("Rotations_Since_Reset") < cpu.read("Count_Limit") - event[1] and cpu.now_ns < end:
                scan()
            for button in ("Stop_Button", "Start_Button"):
                if button == "Start_Button":
                    presses.append(cpu.now_ns)
                cpu.queue_write(button, True)
                run_for(0.1)
                cpu.queue_write(button, False)
                scan()
        elif kind == "offline":
            link.offline = True
            offline_until = cpu.now_ns + int(event[1] * 1e9)
            offline_windows.append((cpu.now_ns, offline_until))
            was_running = s.drive.running
            run_for(event[1])
            if event[1] > 1.0 + 2 * CYCLE_MS / 1000:
                # (7) the drive's watchdog has stopped it: nothing stuck running on the drive.
                assert not s.drive.running
            if event[1] * 1e9 > NO_RESPONSE_NS + STOP_BOUND_NS:
                assert cpu.read("Comm_Fault") or not was_running and cpu.read("Comm_Error_Count") > 0
    run_for(1.0)
    checked_until = cpu.now_ns
    run_for(STOP_BOUND_NS / 1e9)  # a trigger in the last scans still gets its bound to reach the wire
    for what in sorted(seen):
        note_event(what)

    # (1) each trigger got a stop write on the drive within the bound (unless the cable was out).
    for t in trigger_times:
        if t > checked_until or offline_near(t, t + STOP_BOUND_NS):
            continue
        assert any(t <= a <= t + STOP_BOUND_NS for a in wire.stops), (t, wire.stops[-5:])
    # (5) on the wire, frames never overlap: each arrives after the previous transaction's shortest time.
    gaps = [b - a for a, b in zip(wire.arrivals, wire.arrivals[1:])]
    assert all(g >= LINE.transaction_ns(8, 7) - 8 * LINE.char_ns for g in gaps)


@settings(max_examples=15, deadline=None)
@given(delay_ms=st.integers(0, 480), limit_reached=st.booleans())
def test_a_start_survives_a_reset_within_the_500_ms_pulse(h, tags, delay_ms, limit_reached):
    """(4) Reset pressed `delay_ms` after Start: the start stands, the drive runs."""
    s, wire = instrumented(h, tags, h.program((18, 6)))
    cpu = s.cpu
    h.start_program(s)
    if limit_reached:
        s.run_for(20)
        assert cpu.read("Program_Completed") and not cpu.read("Program_Active")
    else:
        h.press(s, "Stop_Button")
        s.run_for(0.5)
    cpu.queue_write("Start_Button", True)
    s.step()
    s.run_for(delay_ms / 1000)
    cpu.queue_write("Reset_Button", True)
    s.step()
    cpu.queue_write("Start_Button", False)
    cpu.queue_write("Reset_Button", False)
    s.run_for(1.0)
    assert cpu.read("Program_Active")
    assert s.drive.running
    assert cpu.read("Rotations_Since_Reset") < 6


def test_count_limit_stops_and_restart_follows_network_20(h, tags):
    """(3) deterministic: limit reached -> stop; start -> count reset; HMI stop -> start keeps counting."""
    s, wire = instrumented(h, tags, h.program((45, 8)))
    cpu = s.cpu
    h.start_program(s)
    s.run_for(30)
    assert cpu.read("Program_Completed") and not s.drive.running
    assert s.observer.stops[-1]["reason"] == "count limit"
    assert wire.stops and wire.stops[-1] > wire.runs[-1]
    h.press(s, "Start_Button")
    assert cpu.read("Rotations_Since_Reset") == 0 and cpu.read("Program_Active")
    s.run_for(3)
    h.press(s, "Stop_Button")
    s.run_for(5)
    counted = cpu.read("Rotations_Since_Reset")
    assert 0 < counted < 8
    h.press(s, "Start_Button")
    assert cpu.read("Rotations_Since_Reset") >= counted and cpu.read("Program_Active")


def test_stop_latency_is_within_the_bound(h, tags):
    """(1) deterministic: the stop button's write reaches the drive within the stated bound."""
    s, wire = instrumented(h, tags, h.program((35, 100)))
    cpu = s.cpu
    h.start_program(s)
    worst = 0
    for k in range(12):
        s.run_for(0.37 + 0.011 * k)  # land the press at varied phases of the read cycle
        t = cpu.now_ns
        cpu.queue_write("Stop_Button", True)
        s.step()
        cpu.queue_write("Stop_Button", False)
        s.run_for(0.3)
        worst = max(worst, min(a for a in wire.stops if a >= t) - t)
        h.press(s, "Start_Button")
    assert worst <= STOP_BOUND_NS
    print(f"worst stop latency {worst / 1e6:.1f} ms (bound {STOP_BOUND_NS / 1e6:.0f} ms)")


def test_temperature_interlock_arms_stops_and_refuses_a_start(h, tags):
    """(2) deterministic: armed at lower + 1 °C; out of range stops the drive; a start is refused meanwhile."""
    s, wire = instrumented(h, tags, h.program((25, 500)))
    cpu, plant = s.cpu, s.plant
    cpu.queue_write("TC1_Lower", 25.0)
    cpu.queue_write("TC1_Upper", 60.0)
    cpu.queue_write("TC1_Active", True)
    plant.override_c[0] = 25.5
    h.start_program(s)
    s.run_for(1)
    assert s.drive.running and not cpu.read("TC1_Interval")  # not armed below lower + 1 °C
    plant.override_c[0] = 26.0
    s.run_for(0.2)
    assert cpu.read("TC1_Interval")
    plant.override_c[0] = 61.0
    s.run_for(0.5)
    assert not s.drive.running and s.observer.stops[-1]["reason"] == "temperature"
    runs = len(wire.runs)
    h.press(s, "Start_Button")
    s.run_for(1)
    assert cpu.read("Start_Refused") and not cpu.read("Program_Active") and len(wire.runs) == runs
    plant.override_c[0] = 40.0
    s.run_for(0.1)  # the PLC sees the new reading at its next input-image read
    h.press(s, "Start_Button")
    s.run_for(1)
    assert s.drive.running
    plant.broken.add(0)
    s.run_for(0.5)
    assert not s.drive.running and s.observer.stops[-1]["reason"] == "thermocouple fault"
    assert cpu.read("TC1_Fault") and cpu.read("TC1_C") == pytest.approx(3276.7)  # a Real tag


def test_a_count_limit_inside_the_run_pulse_stops_once(h, tags):
    """Issue 11 item 8: stopped one rotation short, started again: the limit falls inside the 500 ms pulse.
    One count-limit stop, one stop write, and the active bit falls once and stays down."""
    s, wire = instrumented(h, tags, h.program((45, 10)))
    cpu = s.cpu
    h.start_program(s)
    while cpu.read("Rotations_Since_Reset") < 9:
        s.step()
    h.press(s, "Stop_Button")
    stops_before, writes_before = cpu.read("Stop_Count"), len(wire.stops)
    cpu.queue_write("Start_Button", True)
    s.step()
    pressed = cpu.now_ns
    active = []
    while cpu.now_ns < pressed + 1_500_000_000:
        s.step()
        cpu.queue_write("Start_Button", False)
        active.append(cpu.read("Program_Active"))
    assert cpu.read("Rotations_Since_Reset") >= 10
    assert cpu.read("Stop_Count") == stops_before + 1 and s.observer.stops[-1]["reason"] == "count limit"
    assert len(wire.stops) == writes_before + 1 and wire.stops[-1] > wire.runs[-1] > pressed - CYCLE_NS
    assert sum(a and not b for a, b in zip(active, active[1:])) == 1  # falls exactly once
    assert not active[-1] and not s.drive.running and cpu.read("Program_Completed")


def test_a_restart_at_the_limit_lives_through_the_stale_trigger_on_the_pulse(h, tags):
    """Thesis §3.5, network 22: the count limit stands when Start is pressed; the restart rule's reset lands a
    scan later (network 18). The pulse carries the start across: the bit comes up once the trigger has gone."""
    s, wire = instrumented(h, tags, h.program((45, 6)))
    cpu = s.cpu
    h.start_program(s)
    s.run_for(15)
    assert cpu.read("Program_Completed") and cpu.read("Stop_Count_Limit") and not s.drive.running
    runs, stops = len(wire.runs), cpu.read("Stop_Count")
    cpu.queue_write("Start_Button", True)
    s.step()
    pulse = [cpu.read("Run_Pulse")]
    assert not cpu.read("Program_Active") and cpu.read("Run_Pulse_Stale")  # the trigger still stands
    s.step()
    assert cpu.read("Rotations_Since_Reset") == 0 and not cpu.read("Stop_Count_Limit")
    assert cpu.read("Program_Active") and cpu.read("Motor_Casing_Fan")
    cpu.queue_write("Start_Button", False)
    for _ in range(40):
        pulse.append(cpu.read("Run_Pulse"))
        s.step()
    assert pulse.count(True) == RUN_PULSE_NS // CYCLE_NS  # 500 ms at 20 ms a scan
    assert s.drive.running and cpu.read("Stop_Count") == stops and len(wire.runs) == runs + 1


def test_a_start_refused_before_initialising_leaves_no_motor_fan(h, tags):
    """Issue 11 item 9: the drive refuses the start (not in bus mode); %Q0.2 must not stay on."""
    s, wire = instrumented(h, tags, h.program((25, 50)))
    cpu = s.cpu
    s.start()
    h.press(s, "Program_Button")
    h.press(s, "Start_Button")
    s.run_for(2.0)
    assert cpu.read("Start_Refused") and not cpu.read("Program_Active") and not s.drive.running
    assert not cpu.read("Motor_Casing_Fan") and not s.io.relays.motor_fan
