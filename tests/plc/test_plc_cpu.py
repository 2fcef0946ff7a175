"""The scan executor: S7 cycle order, system and clock memory, monitoring, modes, forces."""
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from plc.clock import RealClock
from plc.cpu import CLOCK_PERIODS_MS, CPU
from plc.errors import AccessError, PLCError, ProgramError, RangeError
from plc.instructions import HSC
from plc.io import NullIO
from plc.program import Network, Program

MS = 1_000_000


def test_an_input_change_is_seen_only_after_the_next_input_image_read(make_cpu):
    seen = []

    def change_terminal(s):
        if s.first_scan:
            bench.io.set_input("%I0.0", True)     # the terminal changes mid-cycle

    bench = make_cpu(change_terminal, lambda s: seen.append(s["Start"]))
    bench.cpu.run(cycles=3)
    assert seen == [False, True, True]


def test_an_output_reaches_the_driver_only_at_the_next_output_image_write(make_cpu):
    bench = make_cpu(lambda s: s.__setitem__("Lamp", True))
    cpu, io = bench.cpu, bench.io
    cpu.startup()
    cpu.scan()
    assert cpu.read("Lamp") and not io.output("%Q0.0") and io.output_writes == 1
    cpu.scan()
    assert io.output("%Q0.0") and io.output_writes == 2 and io.last_write_ns == 1 * MS


def test_startup_clears_inputs_and_non_retentive_memory_and_runs_ob100(make_cpu):
    order = []

    class OB100(Network):
        number = 1

        def run(self, s):
            order.append(("OB100", s["%I0.0"], s["Count"], s["Kept"]))
            s["Count"] = 7

    bench = make_cpu(lambda s: order.append(("OB1", s.first_scan, s.initial_call)), startup=OB100())
    cpu = bench.cpu
    cpu.startup()
    cpu.memory.write("%I0.0", True)
    cpu.memory.write("%MW10", 3, "Int")
    cpu.memory.write("%MW12", 4, "Int")
    cpu.scan()
    cpu.stop("test")
    cpu.startup()
    cpu.scan()
    cpu.scan()
    assert order == [("OB100", False, 0, 0), ("OB1", True, True),
                     ("OB100", False, 0, 4), ("OB1", True, True), ("OB1", False, False)]
    assert cpu.read("Kept") == 4 and cpu.read("Count") == 7


def test_system_memory_byte(make_cpu):
    seen = []
    bench = make_cpu(lambda s: seen.append((s["%M1.0"], s["%M1.2"], s["%M1.3"])))
    bench.cpu.run(cycles=3)
    assert seen == [(True, True, False), (False, True, False), (False, True, False)]


def test_system_and_clock_memory_are_configurable(make_cpu):
    seen = []
    bench = make_cpu(lambda s: seen.append((s["%MB100"], s["%MB0"], s["%MB1"])),
                     system_memory_byte=100, clock_memory_byte=None)
    bench.cpu.run(cycles=2)
    assert seen == [(0x05, 0, 0), (0x04, 0, 0)]


@settings(max_examples=16, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.integers(0, 7), st.sampled_from([1, 2, 5, 10, 25, 50]))
def test_clock_memory_bits_have_their_periods_in_virtual_time(make_cpu, bit, cycle_ms):
    period = CLOCK_PERIODS_MS[bit]
    samples = []
    bench = make_cpu(lambda s: samples.append((s.now_ms, s[f"%M0.{bit}"])), cycle_ms=cycle_ms)
    bench.cpu.run(until=3 * period * MS)
    rises = [t for (t, v), (_, before) in zip(samples[1:], samples) if v and not before]
    falls = [t for (t, v), (_, before) in zip(samples[1:], samples) if before and not v]
    assert rises == [period // 2 + k * period for k in range(3)]
    assert falls == [(k + 1) * period for k in range(2)]
    high = sum(v for _, v in samples)
    assert high * 2 == len(samples)                 # 1:1 duty cycle


def test_an_overrun_calls_ob80_and_a_second_overrun_in_one_cycle_stops(make_cpu):
    events = []

    class OB80(Network):
        number = 1

        def run(self, s):
            events.append(s.event["cycle_ns"])

    def slow(s):
        if s.now_ms == 2:
            bench.clock.consume(200 * MS)      # over 150 ms once: time error
        if s.now_ms == 205:
            bench.clock.consume(310 * MS)      # over 2 x 150 ms: STOP

    bench = make_cpu(slow, lambda s: s.__setitem__("Lamp", True), time_error=OB80(), safe_outputs={"Fan": True})
    cpu = bench.cpu
    cpu.run(cycles=3)
    assert cpu.mode == "RUN" and events == [201 * MS]
    assert [d["kind"] for d in cpu.diagnostics] == ["startup", "time_error"]
    n = cpu.run(cycles=50)
    assert cpu.mode == "STOP" and n == 3 and "exceeded twice" in cpu.stop_reason
    assert bench.io.output("%Q0.1") and not bench.io.output("%Q0.0")     # safe values reached the driver
    with pytest.raises(PLCError, match="STOP"):
        cpu.scan()


def test_a_slow_virtual_cycle_is_a_time_error_each_cycle(make_cpu):
    bench = make_cpu(lambda s: None, cycle_ms=160)
    bench.cpu.run(cycles=3)
    assert [d["kind"] for d in bench.cpu.diagnostics].count("time_error") == 3
    assert bench.cpu.mode == "RUN"


def test_max_cycle_time_is_configurable(make_cpu):
    bench = make_cpu(lambda s: None, cycle_ms=25, max_cycle_ms=10)
    bench.cpu.run(cycles=5)
    assert bench.cpu.mode == "STOP"


def test_minimum_cycle_time_pads_the_cycle(make_cpu):
    starts = []
    bench = make_cpu(lambda s: starts.append(s.now_ms), cycle_ms=1, min_cycle_ms=10)
    bench.cpu.run(cycles=4)
    assert starts == [0, 10, 20, 30]


def test_forced_inputs_before_and_forced_outputs_after_the_program(make_cpu):
    seen = []

    def body(s):
        seen.append(s["Start"])
        s["Lamp"] = False
        seen.append(s["Lamp"])

    bench = make_cpu(body)
    cpu, io = bench.cpu, bench.io
    cpu.force("Start", True)
    cpu.force("%Q0.0", True)
    cpu.run(cycles=3)
    assert seen == [True, False] * 3
    assert io.output("%Q0.0") and cpu.read("Lamp")       # the force wins after the program
    assert cpu.forces == {"Start": True, "%Q0.0": True}
    cpu.unforce("Start")
    cpu.unforce()
    cpu.run(cycles=2)
    assert seen[-2:] == [False, False] and not io.output("%Q0.0")


def test_modify_is_a_one_off_write(make_cpu):
    seen = []

    def body(s):
        seen.append((s["Count"], s["Start"]))
        s["Count"] = s["Count"] + 1

    bench = make_cpu(body)
    cpu = bench.cpu
    cpu.run(cycles=2)
    cpu.modify("Count", 100)
    cpu.modify("%I0.0", True)      # an input modify lasts until the next input-image read
    cpu.run(cycles=2)
    assert seen == [(0, False), (1, False), (100, True), (101, False)]


def test_force_only_inputs_and_outputs_and_values_are_checked(make_cpu):
    cpu = make_cpu(lambda s: None).cpu
    with pytest.raises(AccessError):
        cpu.force("Count", 1)
    with pytest.raises(RangeError):
        cpu.force("Lamp", 5)
    with pytest.raises(RangeError):
        cpu.modify("Count", 40000)


def test_queue_write_applies_at_the_next_cycle_and_respects_access_and_limits(make_cpu):
    seen = []
    bench = make_cpu(lambda s: seen.append(s["Speed_Set"]))
    cpu = bench.cpu
    cpu.run(cycles=1)
    cpu.queue_write("Speed_Set", 25.0)
    assert cpu.read("Speed_Set") == 0.0
    cpu.run(cycles=1)
    assert seen == [0.0, 25.0]
    with pytest.raises(AccessError):
        cpu.queue_write("Lamp", True)
    with pytest.raises(RangeError):
        cpu.queue_write("Speed_Set", 46)
    with pytest.raises(RangeError):
        cpu.queue_write("Count", 1.5)
    with pytest.raises(KeyError):
        cpu.queue_write("Nope", 1)


def test_stp_stops_at_the_end_of_the_cycle(make_cpu):
    ran = []
    bench = make_cpu(lambda s: s.stop("STP"), lambda s: ran.append(s.now_ms))
    assert bench.cpu.run(cycles=5) == 1
    assert bench.cpu.mode == "STOP" and bench.cpu.stop_reason == "STP" and ran == [0]


def test_a_failing_network_stops_the_cpu_with_safe_outputs(make_cpu):
    def body(s):
        s["Lamp"] = True
        if s.now_ms == 1:
            s["Count"] = 99999

    bench = make_cpu(body, safe_outputs={"%Q0.1": True})
    with pytest.raises(ProgramError) as info:
        bench.cpu.run(cycles=5)
    assert info.value.network == 1 and bench.cpu.mode == "STOP"
    assert "Count" in bench.cpu.stop_reason
    assert not bench.io.output("%Q0.0") and bench.io.output("%Q0.1")


def test_safe_outputs_must_be_outputs(tags):
    from plc.clock import VirtualClock
    from plc.config import CPUConfig
    with pytest.raises(AccessError):
        CPU(Program([]), tags, NullIO(), VirtualClock(), CPUConfig(safe_outputs={"Count": 1}))


def test_hsc_count_appears_at_its_input_address(make_cpu):
    hsc = HSC("HSC1")
    seen = []
    bench = make_cpu(lambda s: seen.append(s["Drum_Count"]), hscs=[hsc])
    bench.cpu.run(cycles=1)
    hsc.pulses(3)
    bench.cpu.run(cycles=1)
    assert seen == [0, 3]


def test_real_clock_keeps_absolute_deadlines(tags):
    from plc.config import CPUConfig
    starts = []

    class Rec(Network):
        number = 1

        def run(self, s):
            starts.append(s.now_ns)

    cpu = CPU(Program([Rec()]), tags, NullIO(), RealClock(), CPUConfig(min_cycle_ms=2))
    cpu.run(cycles=6)
    t0 = starts[0]
    # a cycle never starts before its slot on the grid t0 + k * 2 ms (late is allowed, never early)
    assert all(t >= t0 + k * 2 * MS for k, t in enumerate(starts))


def test_a_stop_in_the_startup_block_leaves_the_cpu_in_stop(make_cpu):
    class OB100(Network):
        number = 1

        def run(self, s):
            s.stop("refuse to start")

    bench = make_cpu(lambda s: None, startup=OB100())
    bench.cpu.startup()
    assert bench.cpu.mode == "STOP" and bench.cpu.stop_reason == "refuse to start"
    assert bench.cpu.run(cycles=3) == 0


def test_queue_write_refuses_a_value_of_the_wrong_kind_before_comparing_limits(make_cpu):
    cpu = make_cpu(lambda s: None).cpu
    with pytest.raises(RangeError):
        cpu.queue_write("Speed_Set", "25")


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.tuples(st.booleans(), st.integers(-32768, 32767)), min_size=1, max_size=30))
def test_images_move_only_at_their_phases(make_cpu, terminals):
    """Whatever the terminals do, scan k sees the terminals set before it, and the driver
    gets in scan k exactly what the program wrote in scan k - 1."""
    seen, written = [], []

    def body(s):
        seen.append((s["Start"], s["Temp1"]))
        s["Lamp"] = s["Start"]
        s["Fan"] = s["Temp1"] > 0
        written.append(bytes(bench.cpu.memory.areas["Q"][:1]))

    bench = make_cpu(body)
    cpu, io = bench.cpu, bench.io
    cpu.startup()
    at_driver = []
    for start, temp in terminals:
        io.set_input("%I0.0", start)
        io.set_input("%IW96", temp, "Int")
        cpu.scan()
        at_driver.append(io.output("%QB0"))
    assert seen == [(start, temp) for start, temp in terminals]
    assert at_driver == [0] + [w[0] for w in written[:-1]]
