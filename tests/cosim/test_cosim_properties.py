"""Interlock properties explored from snapshots of risky states.

Each risky state is reached once (module fixture) and snapshot: the count limit one rotation
away, an armed thermometer half a degree under its upper limit, and the cable about to be cut
with a write to the drive on the wire. Hypothesis then restores it for every example and
explores a continuation from there, so every example starts at the edge instead of spending
most of its scans getting there. The wire is watched by a wrapper on the link's slave handler;
it is part of the bench's object graph, so a restore takes what it saw back too.

The bound is docs/program.md's (tests/program/test_program_interlocks.py states it): a stop
trigger reaches the drive's terminals within 4 scans plus two transactions and a cycle of phase.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import pytest
from hypothesis import HealthCheck, event, given, settings, strategies as st

from job.harness import Harness
from job.session import Timing
from networks.n03_05_send_logic import WRITING
from networks.program_file import TestProgram
from plc.rtu_line import LineFormat
from rig.profile import Role

CYCLE_MS = 20.0
CYCLE_NS = int(CYCLE_MS * 1e6)
LINE = LineFormat(9600)
LONGEST_TX_NS = LINE.transaction_ns(8, 9)
STOP_BOUND_NS = 4 * CYCLE_NS + 2 * LONGEST_TX_NS + CYCLE_NS
RESP_TO_NS = 1_000_000_000 + 8 * LINE.char_ns
NO_RESPONSE_NS = 3 * RESP_TO_NS
EXPLORE = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@dataclass
class Wire:
    """Command writes that reached the drive, with their arrival times."""

    command_address: int
    run_value: int
    runs: list[int] = field(default_factory=list)
    stops: list[int] = field(default_factory=list)

    def wrap(self, handle):
        def handle_frame(frame: bytes, now_ns: int):
            if frame[1] == 6 and int.from_bytes(frame[2:4], "big") == self.command_address:
                (self.runs if int.from_bytes(frame[4:6], "big") == self.run_value else self.stops).append(now_ns)
            return handle(frame, now_ns)
        return handle_frame


def bench(*steps: tuple[float, int], count_limit: int | None = None) -> tuple[Harness, Wire]:
    prog = TestProgram(name="risky", steps=[{"speed_kmh": v, "rotations": n} for v, n in steps],
                       count_limit=count_limit)
    h = Harness.build(prog, plant="standin", trace=False, timing=Timing(cycle_ms=CYCLE_MS, plant_step_ms=CYCLE_MS),
                      actions=[])
    profile = h.session.drive.profile
    wire = Wire(profile.base_address(profile.field(Role.command)), profile.command.run_input)
    link = h.session.port.link
    link._handle = wire.wrap(link._handle)
    return h, wire


def press(h: Harness, button: str) -> None:
    h.session.cpu.queue_write(button, True)
    h.run_for(0.1)
    h.session.cpu.queue_write(button, False)
    h.step()


def start(h: Harness) -> None:
    press(h, "Init_Button")
    h.run_for(0.3)
    press(h, "Program_Button")
    press(h, "Start_Button")


class Watch:
    """Checks every cycle that a stop trigger's rise reaches the wire within the bound and drops the active bit."""

    def __init__(self, h: Harness, wire: Wire, trigger: str) -> None:
        self.h, self.wire, self.trigger = h, wire, trigger
        self.was = h.read(trigger)
        self.rises: list[int] = []
        self._rose = False

    def __call__(self, h: Harness) -> None:
        assert h.session.cpu.mode == "RUN", h.session.cpu.stop_reason
        now = h.session.cpu.now_ns - CYCLE_NS
        up = h.read(self.trigger)
        if self._rose and up:
            # Network 17 runs before the trigger's network (21, 26): it drops the bit in the next scan.
            assert not h.read("Program_Active")
        self._rose = up and not self.was
        if self._rose:
            self.rises.append(now)
        self.was = up

    def check(self, offline: list[tuple[int, int]] = ()) -> None:
        for t in self.rises:
            if any(a <= t + STOP_BOUND_NS and b + RESP_TO_NS + LONGEST_TX_NS >= t for a, b in offline):
                continue
            assert any(t <= w <= t + STOP_BOUND_NS for w in self.wire.stops), (t, self.wire.stops[-3:])


@pytest.fixture(scope="module")
def near_count_limit():
    h, wire = bench((45.0, 40), count_limit=12)
    start(h)
    assert h.run_until(lambda b: b.read("Rotations_Since_Reset") >= b.read("Count_Limit") - 1, max_cycles=5000)
    assert h.read("Program_Active") and h.session.drive.running
    return h, wire, h.snapshot()


@settings(EXPLORE)
@given(moves=st.lists(st.tuples(st.floats(0.0, 0.6), st.sampled_from(["wait", "Start_Button", "Stop_Button",
                                                                        "Reset_Button"])), max_size=4))
def test_the_count_limit_stops_the_drive_in_every_continuation(near_count_limit, moves):
    h, wire, snap = near_count_limit
    h.restore(snap)
    assert h.read("Rotations_Since_Reset") == h.read("Count_Limit") - 1     # at the edge, every example
    watch = Watch(h, wire, "Stop_Count_Limit")
    for gap, move in moves:
        h.run_for(gap, on_cycle_end=watch)
        if move != "wait":
            press(h, move)
            watch(h)
    h.run_for(1.5, on_cycle_end=watch)
    watch.check()
    if h.read("Count_Limit_Reached") and not h.read("Program_Active"):
        event("limit reached, stopped")
        assert not h.session.drive.running or wire.stops[-1] > (wire.runs or [0])[-1]
    for t in watch.rises:
        event("count-limit stop")


@pytest.fixture(scope="module")
def near_temperature_limit():
    h, wire = bench((25.0, 500))
    for name, value in (("TC1_Lower", 25.0), ("TC1_Upper", 60.0), ("TC1_Active", True)):
        h.session.cpu.queue_write(name, value)
    plant = h.session.plant
    plant.override_c[0] = 59.5
    start(h)
    h.run_for(1.0)
    assert h.read("TC1_Interval") and h.read("Program_Active") and h.session.drive.running
    return h, wire, h.snapshot()


@settings(EXPLORE)
@given(walk=st.lists(st.tuples(st.floats(0.02, 0.5), st.floats(58.0, 62.0)), min_size=1, max_size=6),
       restart=st.booleans())
def test_an_armed_thermometer_over_its_limit_stops_every_continuation(near_temperature_limit, walk, restart):
    h, wire, snap = near_temperature_limit
    h.restore(snap)
    plant = h.session.plant
    assert plant.override_c[0] == 59.5 and h.read("Program_Active")
    watch = Watch(h, wire, "Stop_Temperature")
    over_since: int | None = None

    def cycle(b: Harness) -> None:
        nonlocal over_since
        watch(b)
        t = b.read("TC1_Raw") / 10
        if t > 60.0:
            now = b.session.cpu.now_ns
            over_since = now if over_since is None else over_since
            if now - over_since > STOP_BOUND_NS:          # never commanded to run past the bound
                assert not b.read("Program_Active")
                assert not any(over_since + STOP_BOUND_NS < r <= now for r in wire.runs)
        else:
            over_since = None

    for gap, celsius in walk:
        plant.override_c[0] = celsius
        h.run_for(gap, on_cycle_end=cycle)
        if restart:
            press(h, "Start_Button")
            cycle(h)
    h.run_for(0.5, on_cycle_end=cycle)
    watch.check()
    event("tripped" if watch.rises else "stayed under")


@pytest.fixture(scope="module")
def write_on_the_wire():
    h, wire = bench((20.0, 3), (35.0, 200))
    start(h)
    h.run_until(lambda b: b.read("Step_Number") == 2, max_cycles=5000)     # the step change writes a speed
    assert h.run_until(lambda b: b.read("Bus_Owner") == WRITING and b.read("MB_BUSY"), max_cycles=500)
    assert h.session.port.link.busy and h.session.drive.running
    return h, wire, h.snapshot()


@settings(EXPLORE)
@given(after_cycles=st.integers(0, 3), outage_s=st.floats(0.05, 4.5), start_after=st.booleans())
def test_a_comm_loss_mid_write_leaves_nothing_running_or_stuck(write_on_the_wire, after_cycles, outage_s,
                                                               start_after):
    h, wire, snap = write_on_the_wire
    h.restore(snap)
    assert h.session.port.link.busy and h.read("Bus_Owner") == WRITING
    link = h.session.port.link

    def cycle(b: Harness) -> None:
        assert b.session.cpu.mode == "RUN", b.session.cpu.stop_reason
        if b.read("Comm_Fault"):
            assert not b.read("Program_Active")

    h.step(after_cycles, on_cycle_end=cycle)
    link.offline = True
    cut = h.session.cpu.now_ns
    was_running = h.session.drive.running
    h.run_for(outage_s, on_cycle_end=cycle)
    link.offline = False
    if outage_s > 1.0 + 2 * CYCLE_MS / 1000:
        assert not h.session.drive.running               # the drive's watchdog stopped it
        event("watchdog stop")
    if outage_s * 1e9 > NO_RESPONSE_NS + STOP_BOUND_NS:
        assert h.read("Comm_Fault") or not was_running and h.read("Comm_Error_Count") > 0
        event("comm fault")
    # The cable is back: within one full no-response time and a read cycle the bus is free again.
    assert h.run_until(lambda b: not b.read("MB_BUSY") and b.read("Bus_Owner") != WRITING,
                       max_cycles=int((NO_RESPONSE_NS + 1e9) / CYCLE_NS), on_cycle_end=cycle)
    assert h.session.cpu.now_ns > cut
    if start_after:
        press(h, "Reset_Button")
        press(h, "Start_Button")
        h.run_for(1.0, on_cycle_end=cycle)
