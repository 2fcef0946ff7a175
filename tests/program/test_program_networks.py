"""Each network's formula and timing against an oracle written from the thesis (§3.5) and SPEC §2.

The networks run alone (or with the one network that feeds them) on a CPU with
the program's tag table and no I/O, so every input is set by the test and every
output is the network's own. The constants below are typed from the thesis and
the SPEC, not imported from the code: a network whose constant or formula drifts
from the description fails here even if the code's tests agree with the code.
"""
from __future__ import annotations

import struct

import pytest
from hypothesis import given, settings, strategies as st

from rig.profile import load_profile
from networks.drive_map import DriveMap
from networks.n03_05_send_logic import WriteDone, WriteFailed
from networks.n15_comm_supervision import CommSupervision
from networks.n16_write_commands import WriteCommands
from networks.n17_stop_request import StopRequest
from networks.n18_rotation_count import RotationCount
from networks.n19_cyclic_step_count import CyclicStepCount
from networks.n20_restart_rule import RestartRule
from networks.n21_count_limit import CountLimit
from networks.n22_run_pulse import RunPulse
from networks.n23_speed_calc import SpeedCalc
from networks.n24_time_remaining import TimeRemaining
from networks.n25_read_thermocouples import ReadThermocouples
from networks.n26_temperature_interlock import TemperatureInterlock
from networks.n27_thermocouple_faults import ThermocoupleFaults
from networks.n28_cooling_control import CoolingControl
from networks.n29_cooling_relays import CoolingRelays
from plc.clock import VirtualClock
from plc.cpu import CPU
from plc.io import NullIO
from plc.program import Program

# --- from the thesis and the SPEC ---------------------------------------------
SUPPLY_HZ_PER_DRUM_HZ = 16.1        # eq. 1.26: 16.1 Hz of drive frequency turns the drum at 1 Hz
KMH_PER_DRUM_HZ = 12.0              # eq. 1.27: 1 Hz of drum rotation is 12 km/h at the surface
RUN_PULSE_MS = 500                  # network 22
INTERLOCK_HYSTERESIS_C = 1.0        # network 26: armed at lower + 1 °C
COOLING_HYSTERESIS_C = 1.0          # network 28 (our choice, docs/program.md): drops out 1 °C below
TYPE_K_C = (-270.0, 1372.0)         # network 27: a type K reading outside this is not a temperature
WIRE_BREAK = 32767                  # SM 1231: overflow / wire break
NO_RESPONSE = 0x80C8                # Modbus_Master: no reply after RETRIES
DRIVE_FAULTED = 0x8384              # Modbus_Master: exception 04 and above
STOP_CODES = {"Stop_Count_Limit": 1, "Stop_Temperature": 2, "Stop_HMI": 3, "Stop_TC_Fault": 4, "Stop_Comm": 5,
              "Stop_Write_Fault": 6}
# NFO Sinus (SPEC §4): register = 0x020C + 4 * ADI; DATA_ADDR = 40001 + register.
NFO_MODE, NFO_SMODE, NFO_FAULT_RESET = (40001 + 0x020C + 4 * adi for adi in (34, 35, 151))
NFO_BUS, NFO_RUN_INPUT, NFO_STOP = 3, 0x101, 0
# Write kinds, as the tag table's Write_Kind describes them.
INIT, MANUAL, SPEED, RUN, STOP, FAULT_RESET = 1, 2, 3, 4, 5, 6
PRESET_BASE = 10                    # preset k is kind 10 + k


def f32(x: float) -> float:
    """A value as a Real tag stores it."""
    return struct.unpack(">f", struct.pack(">f", x))[0]


class Bench:
    """A few networks alone on a CPU with the program's tags; `scan(**inputs)` sets tags, then scans."""

    def __init__(self, tags, *networks, cycle_ms: float = 10.0) -> None:
        self.cpu = CPU(Program(networks), tags, NullIO(), VirtualClock(round(cycle_ms * 1e6)))
        self.cpu.startup()

    def scan(self, **inputs) -> "Bench":
        for tag, value in inputs.items():
            self.cpu.modify(tag, value)
        self.cpu.scan()
        return self

    def __getitem__(self, tag: str):
        return self.cpu.read(tag)

    @property
    def last_start_ms(self) -> float:
        """When the scan that just ran started [ms]."""
        return (self.cpu.now_ns - self.cpu.clock.cycle_ns) / 1e6


@pytest.fixture(scope="module")
def nfo():
    return DriveMap.from_profile(load_profile("nfo-sinus"))


# --- network 22: the run pulse --------------------------------------------------

@settings(max_examples=30, deadline=None)
@given(cycle_ms=st.sampled_from([5.0, 7.0, 10.0, 20.0]), hold_ms=st.integers(10, 900),
       lead_scans=st.integers(1, 5))
def test_n22_pulse_holds_the_start_for_500_ms_and_sets_the_bit_on_every_scan_of_it(tags, cycle_ms, hold_ms, lead_scans):
    b = Bench(tags, RunPulse(), cycle_ms=cycle_ms)
    for _ in range(lead_scans):
        b.scan(Program_Mode=True)
    press_ms = b.cpu.now_ns / 1e6
    while b.cpu.now_ns / 1e6 < press_ms + 1200:
        t = b.cpu.now_ns / 1e6
        # Something else drops the bit every scan: the pulse must set it again, scan after scan.
        b.scan(Start_Button=t < press_ms + hold_ms, Program_Active=False, Motor_Fan=False)
        inside = t - press_ms < RUN_PULSE_MS  # TP: not stretched by a long press, not cut by a short one
        assert b["Run_Pulse"] == inside, (t - press_ms, hold_ms)
        assert b["Program_Active"] == inside and b["Motor_Fan"] == inside


def test_n22_a_second_press_during_the_pulse_does_not_extend_it(tags):
    b = Bench(tags, RunPulse())
    b.scan(Program_Mode=True, Start_Button=True)
    for k in range(1, 60):
        b.scan(Start_Button=k in (20, 21, 22, 40, 41))  # presses at 200 and 400 ms
        assert b["Run_Pulse"] == (k * 10 < RUN_PULSE_MS)


@pytest.mark.parametrize("stop", ["Stop_Temperature", "Stop_TC_Fault", "Comm_Fault", "Stop_HMI", "Start_Refused",
                                  "Stop_Write_Fault"])
def test_n22_a_stop_during_the_pulse_ends_it_for_good(tags, stop):
    b = Bench(tags, RunPulse())
    b.scan(Program_Mode=True, Start_Button=True)
    assert b["Program_Active"] and b["Run_Pulse"]
    b.scan(Start_Button=False, Program_Active=False, **{stop: True})
    assert not b["Run_Pulse"] and not b["Program_Active"]
    b.scan(**{stop: False})  # the stop goes away within the 500 ms: the start is not revived
    for _ in range(10):
        b.scan(Program_Active=False)
        assert not b["Run_Pulse"] and not b["Program_Active"]


def test_n22_acts_only_in_program_control(tags):
    b = Bench(tags, RunPulse())
    b.scan(Program_Mode=False, Start_Button=True)
    assert not b["Program_Active"] and not b["Motor_Fan"]


def test_n22_waits_for_a_count_limit_that_stood_at_the_press_but_stops_for_a_new_one(tags):
    # The limit stood at the press (a restart): nothing is set until the reset has cleared it, then the bit comes.
    b = Bench(tags, RunPulse())
    b.scan(Program_Mode=True, Stop_Count_Limit=True, Start_Button=True)
    assert b["Run_Pulse"] and b["Run_Pulse_Stale"] and not b["Program_Active"] and not b["Motor_Fan"]
    for _ in range(3):
        b.scan(Start_Button=False)
        assert b["Run_Pulse"] and not b["Program_Active"]
    b.scan(Stop_Count_Limit=False)
    assert b["Program_Active"] and b["Motor_Fan"] and not b["Run_Pulse_Stale"]
    # A limit reached during the pulse (a new trigger): the pulse gives up, once, and stays given up.
    b.scan(Stop_Count_Limit=True, Program_Active=False)
    assert not b["Run_Pulse"] and not b["Program_Active"]
    b.scan(Stop_Count_Limit=False)
    assert not b["Run_Pulse"] and not b["Program_Active"]


# --- networks 23 and 24: speed and time remaining -----------------------------

STEP = st.tuples(st.integers(1, 7), st.integers(1, 1_000_000))


@settings(max_examples=60, deadline=None)
@given(steps=st.lists(STEP, min_size=1, max_size=16), pick=st.integers(0, 16), data=st.data(),
       presets=st.lists(st.floats(1.0, 80.0), min_size=7, max_size=7), out_hz=st.floats(0, 80))
def test_n23_n24_speed_and_time_remaining_follow_eq_1_26_and_1_27(tags, steps, pick, data, presets, out_hz):
    b = Bench(tags, SpeedCalc(), TimeRemaining())
    table = {}
    for i, (preset, rotations) in enumerate(steps, start=1):
        table[f"Step{i}_Preset"], table[f"Step{i}_Rotations"] = preset, rotations
    step = min(pick, len(steps))
    limit = data.draw(st.integers(1, 50_000_000))
    done = data.draw(st.integers(0, limit + 1000))
    b.scan(**table, **{f"Preset{k}_Hz": hz for k, hz in enumerate(presets, start=1)}, Step_Number=step,
           Count_Limit=limit, Rotations_Since_Reset=done, Drive_Output_Hz=out_hz)
    preset, rotations = steps[max(step, 1) - 1]   # step 0 (not started) shows step 1
    drum_hz = f32(presets[preset - 1]) / SUPPLY_HZ_PER_DRUM_HZ
    assert b["Active_Preset"] == preset and b["Step_Target"] == rotations
    assert b["Drum_Hz_Wanted"] == pytest.approx(drum_hz, rel=1e-6)
    assert b["Speed_Wanted_kmh"] == pytest.approx(drum_hz * KMH_PER_DRUM_HZ, rel=1e-6)
    assert b["Speed_Actual_kmh"] == pytest.approx(f32(out_hz) / SUPPLY_HZ_PER_DRUM_HZ * KMH_PER_DRUM_HZ,
                                                  rel=1e-6, abs=1e-9)
    for k, hz in enumerate(presets, start=1):
        assert b[f"Preset{k}_kmh"] == pytest.approx(f32(hz) / SUPPLY_HZ_PER_DRUM_HZ * KMH_PER_DRUM_HZ, rel=1e-6)
    # Remaining time [s] = remaining rotations / drum rotational frequency [Hz] (not km/h).
    assert b["Time_Remaining_s"] == pytest.approx(max(limit - done, 0) / drum_hz, rel=1e-6)


def test_n23_n24_the_thesis_numbers(tags):
    """16.1 Hz is 1 Hz of drum and 12 km/h; 600 rotations to go at 1 Hz take 600 s."""
    b = Bench(tags, SpeedCalc(), TimeRemaining())
    b.scan(Step1_Preset=1, Step1_Rotations=1000, Preset1_Hz=16.1, Step_Number=1, Count_Limit=1000,
           Rotations_Since_Reset=400, Drive_Output_Hz=32.2)
    assert b["Drum_Hz_Wanted"] == pytest.approx(1.0, rel=1e-6)
    assert b["Speed_Wanted_kmh"] == pytest.approx(12.0, rel=1e-6)
    assert b["Speed_Actual_kmh"] == pytest.approx(24.0, rel=1e-6)
    assert b["Time_Remaining_s"] == pytest.approx(600.0, rel=1e-6)
    b.scan(Preset1_Hz=0.0)
    assert b["Time_Remaining_s"] == 0.0  # no speed: no estimate, not a division by zero


# --- networks 25-27: thermocouples and the temperature interlock --------------

TC_EVENT = st.one_of(
    st.tuples(st.just("raw"), st.integers(0, 3), st.one_of(st.integers(-50, 1300).map(lambda r: r * 5),
                                                           st.integers(-32768, 32767), st.just(WIRE_BREAK))),
    st.tuples(st.just("active"), st.integers(0, 3), st.booleans()),
    st.tuples(st.just("limits"), st.integers(0, 3), st.integers(-40, 120), st.integers(0, 160)),
)


@settings(max_examples=80, deadline=None)
@given(events=st.lists(TC_EVENT, min_size=1, max_size=25))
def test_n25_n27_interlock_and_faults_follow_the_thesis(tags, events):
    """N26: armed once an active thermometer reaches lower + 1 °C; armed and outside [lower, upper] stops.
    N27: a reading outside the type K range (wire break included) is a fault, and a stop if active."""
    b = Bench(tags, ReadThermocouples(), TemperatureInterlock(), ThermocoupleFaults())
    raw, active, armed = [200] * 4, [False] * 4, [False] * 4
    lower, upper = [10.0] * 4, [80.0] * 4
    b.scan(**{f"TC{n + 1}_Lower": 10.0 for n in range(4)}, **{f"TC{n + 1}_Upper": 80.0 for n in range(4)},
           **{f"TC{n + 1}_Raw": 200 for n in range(4)})
    for kind, n, *args in events:
        if kind == "raw":
            raw[n] = args[0]
            b.scan(**{f"TC{n + 1}_Raw": raw[n]})
        elif kind == "active":
            active[n] = args[0]
            b.scan(**{f"TC{n + 1}_Active": active[n]})
        else:
            lo = args[0] * 0.5                 # on a 0.5 °C grid, so readings land exactly on the limits
            lower[n], upper[n] = lo, lo + args[1] * 0.5
            b.scan(**{f"TC{n + 1}_Lower": lower[n], f"TC{n + 1}_Upper": upper[n]})
        stop, tc_stop = False, False
        for i in range(4):
            t = f32(raw[i] / 10)
            fault = not TYPE_K_C[0] <= raw[i] / 10 <= TYPE_K_C[1]
            assert b[f"TC{i + 1}_C"] == t
            assert b[f"TC{i + 1}_Fault"] == fault
            if not active[i]:
                armed[i] = False
            elif not fault and t >= lower[i] + INTERLOCK_HYSTERESIS_C:
                armed[i] = True
            assert b[f"TC{i + 1}_Interval"] == armed[i]
            stop |= active[i] and armed[i] and not fault and (t < lower[i] or t > upper[i])
            tc_stop |= active[i] and fault
        assert b["Stop_Temperature"] == stop
        assert b["Stop_TC_Fault"] == tc_stop


@pytest.mark.parametrize("reading,stops", [(59.9, False), (60.0, False), (60.1, True),
                                           (25.0, False), (24.9, True)])
def test_n26_the_limits_themselves_are_inside_the_interval(tags, reading, stops):
    b = Bench(tags, ReadThermocouples(), TemperatureInterlock())
    b.scan(TC1_Lower=25.0, TC1_Upper=60.0, TC1_Active=True, TC1_Raw=400)
    assert b["TC1_Interval"]
    b.scan(TC1_Raw=round(reading * 10))
    assert b["Stop_Temperature"] == stops


def test_n26_is_not_armed_below_lower_plus_hysteresis(tags):
    b = Bench(tags, ReadThermocouples(), TemperatureInterlock())
    b.scan(TC1_Lower=25.0, TC1_Upper=60.0, TC1_Active=True, TC1_Raw=259)
    assert not b["TC1_Interval"]
    b.scan(TC1_Raw=100)  # far below the lower limit, but never armed: no stop (thesis §3.2)
    assert not b["Stop_Temperature"]
    b.scan(TC1_Raw=260)
    assert b["TC1_Interval"]
    b.scan(TC1_Raw=100)
    assert b["Stop_Temperature"]


# --- networks 28 and 29: cooling ---------------------------------------------

@settings(max_examples=60, deadline=None)
@given(limit=st.integers(20, 100), fan=st.booleans(),
       temps=st.lists(st.tuples(st.integers(-8, 8), st.integers(-8, 8), st.booleans(), st.booleans()),
                      min_size=1, max_size=30))
def test_n28_n29_cooling_hysteresis_and_one_method(tags, limit, fan, temps):
    b = Bench(tags, ReadThermocouples(), CoolingControl(), CoolingRelays())
    b.scan(Cooling_Limit=float(limit), Cooling_Method=fan, Cooling_On=True)
    demand = False
    for d1, d2, broken, on in temps:
        r1, r2 = (limit * 10 + 5 * d1), (WIRE_BREAK if broken else limit * 10 + 5 * d2)
        b.scan(TC1_Raw=r1, TC2_Raw=r2, TC3_Raw=WIRE_BREAK, TC4_Raw=WIRE_BREAK, Cooling_On=on)
        hottest = max([r1 / 10] + ([] if broken else [r2 / 10]))
        if not on:
            demand = False
        elif hottest > limit:
            demand = True
        elif hottest < limit - COOLING_HYSTERESIS_C:
            demand = False
        assert b["Cooling_Demand"] == demand
        assert (b["Air_Valve"], b["Fan_Outlet"]) == (demand and not fan, demand and fan)


def test_n28_no_valid_reading_no_cooling(tags):
    b = Bench(tags, ReadThermocouples(), CoolingControl(), CoolingRelays())
    b.scan(Cooling_Limit=40.0, Cooling_On=True, TC1_Raw=500)
    assert b["Cooling_Demand"]
    b.scan(TC1_Raw=WIRE_BREAK, TC2_Raw=WIRE_BREAK, TC3_Raw=WIRE_BREAK, TC4_Raw=WIRE_BREAK)
    assert not b["Cooling_Demand"] and not b["Air_Valve"]


@pytest.mark.parametrize("bits", range(32))
def test_n29_relays_truth_table(tags, bits):
    air, fan, test_air, test_fan, motor = (bool(bits >> k & 1) for k in range(5))
    b = Bench(tags, CoolingRelays())
    b.scan(Air_Run=air, Fan_Run=fan, Test_Air=test_air, Test_Fan=test_fan, Motor_Fan=motor)
    assert b["Air_Valve"] == (air or test_air)
    assert b["Fan_Outlet"] == (fan or test_fan)
    assert b["Motor_Casing_Fan"] == motor
    assert b.cpu.read("%Q0.0") == b["Air_Valve"] and b.cpu.read("%Q0.2") == motor


# --- networks 17-21: stop request, counts, restart, count limit ----------------

@settings(max_examples=60, deadline=None)
@given(rounds=st.lists(st.fixed_dictionaries({t: st.booleans() for t in STOP_CODES}), min_size=1, max_size=12))
def test_n17_stop_request_drops_the_active_and_fan_bits_and_counts_each_rising_trigger(tags, rounds):
    b = Bench(tags, StopRequest())
    before = dict.fromkeys(STOP_CODES, False)
    count, reason = 0, 0
    for triggers in rounds:
        inputs = {t: v for t, v in triggers.items() if t != "Stop_HMI"}
        b.scan(Stop_Button=triggers["Stop_HMI"], Program_Active=True, Motor_Fan=True, Req_Stop=False, **inputs)
        rising = [t for t in STOP_CODES if triggers[t] and not before[t]]
        count += len(rising)
        reason = STOP_CODES[rising[-1]] if rising else reason
        any_trigger = any(triggers.values())
        assert b["Stop_Request"] == any_trigger
        assert b["Program_Active"] == (not any_trigger) and b["Motor_Fan"] == (not any_trigger)
        assert b["Req_Stop"] == bool(rising)
        assert b["Stop_Count"] == count and b["Stop_Reason"] == reason
        before = triggers


@settings(max_examples=60, deadline=None)
@given(start=st.integers(-2**31, 2**31 - 1), moves=st.lists(st.tuples(st.integers(0, 5000), st.booleans(),
                                                                       st.booleans()), max_size=15))
def test_n18_n19_counts_are_differences_from_the_stored_total_in_dint(tags, start, moves):
    b = Bench(tags, RotationCount(), CyclicStepCount())
    wrap = lambda v: (v + 2**31) % 2**32 - 2**31  # noqa: E731 - DInt arithmetic
    total = start
    b.scan(HSC1_Count=total, Reset_Button=True, Step_Trigger=True)
    ref, step_ref = total, total
    button = True
    for n, press, trigger in moves:
        total = wrap(total + n)
        b.scan(HSC1_Count=total, Reset_Button=press, Step_Trigger=trigger)
        if press and not button:
            ref = total
        if trigger:
            step_ref = total
        button = press
        assert b["Rotations_Since_Reset"] == wrap(total - ref)
        assert b["Step_Rotations"] == wrap(total - step_ref)
        assert not b["Step_Trigger"]


def test_n18_does_the_restart_rules_reset_in_the_next_scan_and_rewinds_only_on_a_stopped_button(tags):
    b = Bench(tags, RotationCount())
    b.scan(HSC1_Count=100, Step_Number=3, Cycle_Number=2)
    b.scan(Count_Reset_Request=True, HSC1_Count=120)
    assert b["Rotations_Since_Reset"] == 0 and not b["Count_Reset_Request"]
    assert b["Step_Number"] == 3  # the restart rule sets the step itself
    b.scan(HSC1_Count=130, Program_Active=True, Reset_Button=True)
    assert b["Rotations_Since_Reset"] == 0 and b["Step_Number"] == 3  # running: the program is not rewound
    b.scan(HSC1_Count=135, Program_Active=False, Reset_Button=False)
    b.scan(Reset_Button=True, Program_Completed=True)
    assert (b["Step_Number"], b["Cycle_Number"], b["Program_Completed"]) == (0, 0, False)


@pytest.mark.parametrize("mode,refused,reached,resets", [
    (True, False, True, True), (True, False, False, False), (False, False, True, False), (True, True, True, False)])
def test_n20_restart_rule_of_section_3_2(tags, mode, refused, reached, resets):
    b = Bench(tags, RestartRule())
    b.scan(Step_Number=4, Cycle_Number=3, Program_Completed=reached)
    b.scan(Start_Button=True, Program_Mode=mode, Start_Refused=refused, Count_Limit_Reached=reached)
    assert b["Count_Reset_Request"] == resets
    assert (b["Step_Number"], b["Cycle_Number"]) == ((1, 1) if resets else (4, 3))
    assert b["Step_Trigger"] == resets
    b.scan(Count_Reset_Request=False)
    assert not b["Count_Reset_Request"]  # on the press's edge only


@settings(max_examples=60, deadline=None)
@given(limit=st.integers(1, 20), seq=st.lists(st.tuples(st.integers(0, 25), st.booleans()), min_size=1, max_size=25))
def test_n21_trigger_rises_while_running_and_stands_until_the_count_falls_below(tags, limit, seq):
    b = Bench(tags, CountLimit())
    b.scan(Count_Limit=limit)
    trigger = completed = False
    for rotations, active in seq:
        b.scan(Rotations_Since_Reset=rotations, Program_Active=active)
        reached = rotations >= limit
        rises = reached and active and not trigger
        trigger = reached and (active or trigger)
        completed = completed or rises
        assert b["Count_Limit_Reached"] == reached
        assert b["Stop_Count_Limit"] == trigger
        assert b["Program_Completed"] == completed


# --- network 16: what goes out first, and the cyclic program ------------------

def test_n16_writes_go_out_in_the_programs_order(tags, nfo):
    """All requests at once: stop, initialise, fault reset, manual, speed, run, then the presets."""
    b = Bench(tags, WriteCommands(nfo))
    reqs = ["Req_Stop", "Req_Init", "Req_Fault_Reset", "Req_Manual", "Req_Speed", "Req_Run",
            *(f"Req_Preset{k}" for k in range(1, 8))]
    b.scan(**dict.fromkeys(reqs, True), Step1_Preset=2, Preset2_Hz_New=24.2)
    kinds = []
    for _ in reqs:
        kinds.append(b["Write_Kind"])
        b.scan(Write_Request=False)  # networks 3-5 have sent it
    assert kinds == [STOP, INIT, FAULT_RESET, MANUAL, SPEED, RUN, *(10 + k for k in range(1, 8))]
    assert not b["Write_Pending"]


def test_n16_the_nfo_writes_are_the_registers_of_spec_4(tags, nfo):
    b = Bench(tags, WriteCommands(nfo))
    expect = {"Req_Init": (NFO_MODE, NFO_BUS), "Req_Fault_Reset": (NFO_FAULT_RESET, 1),
              "Req_Run": (NFO_SMODE, NFO_RUN_INPUT), "Req_Stop": (NFO_SMODE, NFO_STOP)}
    for req, (addr, value) in expect.items():
        b.scan(**{req: True}, Write_Request=False)
        assert (b["Write_Addr"], b["Write_Data0"], b["Write_Len"]) == (addr, value, 1), req


@pytest.mark.parametrize("kind, req, back", [(RUN, "Req_Run", False), (SPEED, "Req_Speed", False),
                                            (INIT, "Req_Init", True), (PRESET_BASE + 3, "Req_Preset3", True)])
def test_n16_a_stop_displaces_a_loaded_write_that_has_not_gone_out(tags, nfo, kind, req, back):
    b = Bench(tags, WriteCommands(nfo))
    b.scan(Program_Mode=True, Step_Number=1, **{req: True})
    assert b["Write_Kind"] == kind
    b.scan(Req_Stop=True)
    # Put back to go after the stop, except a start's or a step's write: no run may follow the stop.
    assert b["Write_Kind"] == STOP and b[req] == back
    b.scan(Req_Stop=True, Bus_Owner=2, Write_Request=True, Write_Kind=RUN)
    assert b["Write_Kind"] == RUN  # already on the wire: not displaced


@settings(max_examples=40, deadline=None)
@given(steps=st.lists(st.integers(1, 9), min_size=1, max_size=5), cycles=st.integers(1, 3))
def test_n16_cyclic_program_walks_the_steps_and_passes(tags, nfo, steps, cycles):
    b = Bench(tags, WriteCommands(nfo))
    table = {f"Step{i}_Rotations": n for i, n in enumerate(steps, start=1)}
    b.scan(**table, **{f"Step{i}_Preset": 1 for i in range(1, len(steps) + 1)}, Steps_In_Program=len(steps),
           Cycles_In_Program=cycles, Program_Mode=True, Program_Active=True, Step_Number=1, Cycle_Number=1)
    visited = [(1, 1)]
    for _ in range(len(steps) * cycles + 3):
        step = b["Step_Number"]
        b.scan(Step_Rotations=steps[step - 1], Step_Trigger=False, Req_Speed=False, Write_Request=True)
        if (b["Step_Number"], b["Cycle_Number"]) != visited[-1]:
            visited.append((b["Step_Number"], b["Cycle_Number"]))
            assert b["Step_Trigger"] and b["Req_Speed"]
        else:
            assert not b["Step_Trigger"]
    assert visited == [(s, c) for c in range(1, cycles + 1) for s in range(1, len(steps) + 1)]


def test_n16_no_start_while_a_stop_trigger_stands_or_out_of_program_control(tags, nfo):
    b = Bench(tags, WriteCommands(nfo))
    b.scan(Start_Button=True)
    assert not b["Req_Run"]  # not in program control
    for stop in ("Stop_Temperature", "Stop_TC_Fault", "Comm_Fault"):
        b.scan(Start_Button=False, Program_Mode=True, **{stop: True})
        b.scan(Start_Button=True)
        assert b["Start_Refused"] and not b["Req_Run"] and not b["Req_Speed"], stop
        b.scan(Start_Button=False, **{stop: False})
    b.scan(Start_Button=True)
    assert not b["Start_Refused"] and b["Req_Speed"] and b["Req_Run"] and b["Step_Number"] == 1


# --- networks 4, 5 and 15: acknowledging, refusals, comm supervision ----------

def test_n04_initialising_asks_for_a_fault_reset_which_clears_the_drive_fault(tags, nfo):
    b = Bench(tags, WriteDone(nfo))
    b.scan(Bus_Owner=2, MB_DONE=True, Write_Kind=INIT, Write_Request=True, Drive_Fault=True)
    assert b["Req_Fault_Reset"] and b["Drive_Fault"] and not b["Write_Request"] and b["Bus_Owner"] == 0
    b.scan(Bus_Owner=2, MB_DONE=True, Write_Kind=FAULT_RESET, Write_Request=True)
    assert not b["Drive_Fault"]


@pytest.mark.parametrize("kind", [SPEED, RUN])
def test_n05_a_refused_start_drops_the_active_and_motor_fan_bits(tags, kind):
    b = Bench(tags, WriteFailed())
    b.scan(Bus_Owner=2, MB_ERROR=True, MB_STATUS=DRIVE_FAULTED, Write_Kind=kind, Write_Request=True,
           Program_Active=True, Motor_Fan=True, Req_Run=True)
    assert b["Start_Refused"] and not b["Program_Active"] and not b["Motor_Fan"] and not b["Req_Run"]
    assert b["Drive_Fault"]
    b.scan(Bus_Owner=2, MB_ERROR=True, MB_STATUS=0x8381, Write_Kind=STOP, Write_Request=True, Drive_Fault=False)
    assert not b["Drive_Fault"]                     # 01 is no drive fault


@pytest.mark.parametrize("status, again", [(0x80C8, True), (0x8380, True), (0x8381, False), (0x8382, True),
                                           (0x8383, True), (0x8384, True)])
def test_n05_a_failed_stop_is_asked_again_unless_the_drive_is_not_in_bus_mode(tags, status, again):
    """Issue 23: a drive switched to local refuses every write but the mode (exception 01 in the NFO profile):
    asking the stop again would hold the bus for ever and count as comm errors; the drive no longer runs
    on our command."""
    b = Bench(tags, WriteFailed())
    b.scan(Bus_Owner=2, MB_ERROR=True, MB_STATUS=status, Write_Kind=STOP, Write_Request=True, Run_Commanded=True,
           Req_Stop=False)
    assert b["Req_Stop"] is again and b["Run_Commanded"] is again


@pytest.mark.parametrize("kind", [SPEED, RUN])
@pytest.mark.parametrize("status", [0x8382, NO_RESPONSE])
def test_n05_a_failed_write_to_a_running_drive_raises_the_write_fault_stop(tags, kind, status):
    """A step change's speed (or a second start) that fails while the drive runs: not a refused start,
    a stop trigger (network 17 then sends the stop), and no run left pending to undo it."""
    b = Bench(tags, WriteFailed(), StopRequest())
    b.scan(Bus_Owner=2, MB_ERROR=True, MB_STATUS=status, Write_Kind=kind, Write_Request=True,
           Program_Active=True, Motor_Fan=True, Req_Run=kind == RUN, Run_Commanded=True)
    assert b["Stop_Write_Fault"] and not b["Start_Refused"]
    assert b["Req_Stop"] and b["Stop_Reason"] == STOP_CODES["Stop_Write_Fault"] and b["Stop_Count"] == 1
    assert not b["Program_Active"] and not b["Motor_Fan"] and not b["Req_Run"]


def test_n04_the_drive_runs_on_command_from_an_acknowledged_run_to_an_acknowledged_stop_or_manual(tags, nfo):
    b = Bench(tags, WriteDone(nfo))
    for kind, commanded in [(SPEED, False), (RUN, True), (SPEED, True), (INIT, True), (STOP, False), (RUN, True),
                            (MANUAL, False)]:
        b.scan(Bus_Owner=2, MB_DONE=True, Write_Kind=kind, Write_Request=True)
        assert b["Run_Commanded"] == commanded, kind
    b.scan(Bus_Owner=2, MB_DONE=False, MB_ERROR=True, Write_Kind=STOP, Write_Request=True, Run_Commanded=True)
    assert b["Run_Commanded"]  # a stop that failed has not stopped it


def test_n16_a_start_clears_the_write_fault(tags, nfo):
    b = Bench(tags, WriteCommands(nfo))
    b.scan(Program_Mode=True, Stop_Write_Fault=True, Start_Button=False)
    assert b["Stop_Write_Fault"]
    b.scan(Start_Button=True)
    assert not b["Stop_Write_Fault"] and b["Req_Run"]


def test_n15_three_errors_or_one_no_response_raise_the_comm_fault(tags):
    b = Bench(tags, CommSupervision())
    for k in range(1, 4):
        b.scan(MB_ERROR=True, MB_STATUS=0x8380, Program_Active=True)
        assert b["Comm_Fault"] == (k == 3) and b["Comm_Error_Count"] == k
    assert b["Stop_Comm"] and not b["Program_Active"] and b["Comm_Reinit"]
    b.scan(MB_ERROR=False, MB_DONE=True)
    assert not b["Comm_Fault"] and b["Comm_Error_Count"] == 0 and not b["Stop_Comm"]
    b.scan(MB_DONE=False, MB_ERROR=True, MB_STATUS=NO_RESPONSE, Program_Active=False)
    assert b["Comm_Fault"] and not b["Stop_Comm"] and b["Comm_Last_Status"] == NO_RESPONSE


# --- networks 1-14: the port, the master, sending and the read cycle -----------

class Line:
    """An in-process link to the emulated NFO drive that records each frame's function and address."""

    def __init__(self) -> None:
        from drive_sim.drive import Drive
        from drive_sim.faults import Faults
        from drive_sim.slave import RtuSlave
        from plc.modbus import Port
        from plc.modbus_link import InProcessLink

        self.drive = Drive(load_profile("nfo-sinus"))
        self.slave = RtuSlave(self.drive, 1, Faults())
        self.frames: list[tuple[int, int]] = []
        self.configured = []
        self.link = InProcessLink(self.handle)
        configure = self.link.configure
        self.link.configure = lambda line, retries, resp: (self.configured.append((line.baud, line.parity)),
                                                           configure(line, retries, resp))
        self.port = Port(self.link)

    def handle(self, frame: bytes, now_ns: int):
        self.frames.append((frame[1], 40001 + int.from_bytes(frame[2:4], "big")))
        return self.slave.handle_frame(frame, now_ns)


def test_n01_configures_9600_no_parity_on_the_first_call_and_on_a_reinit(tags):
    from networks.n01_comm_load import CommLoad

    line = Line()
    b = Bench(tags, CommLoad(line.port))
    b.scan()
    assert line.configured == [(9600, "N")] and b["MB_Comm_Done"] and b["MB_Comm_Status"] == 0
    for _ in range(3):
        b.scan()
    assert line.configured == [(9600, "N")] and not b["MB_Comm_Done"]
    b.scan(Comm_Reinit=True)
    assert line.configured == [(9600, "N")] * 2 and not b["Comm_Reinit"] and b["MB_Comm_Req"]


def test_n02_reads_and_writes_through_the_one_master(tags):
    from networks.n02_modbus_master import ModbusMaster

    line = Line()
    b = Bench(tags, ModbusMaster(line.port))
    b.scan(MB_MODE=0, MB_DATA_ADDR=NFO_MODE, MB_DATA_LEN=1, MB_REQ=True)
    assert not b["MB_REQ"] and b["MB_BUSY"]  # fired and dropped, for a fresh edge next time
    done = []
    for _ in range(5):
        b.scan()
        done.append(b["MB_DONE"])
    assert done.count(True) == 1 and b["MB_Data0"] == 1  # local mode; DONE for one scan
    assert line.frames == [(3, NFO_MODE)]
    b.scan(MB_MODE=1, MB_DATA_ADDR=NFO_MODE, MB_DATA_LEN=1, MB_Data0=NFO_BUS, MB_REQ=True)
    for _ in range(5):
        b.scan()
    assert line.drive.in_bus_mode and line.frames[-1] == (6, NFO_MODE)
    b.scan(MB_MODE=0, MB_DATA_ADDR=20001, MB_DATA_LEN=1, MB_REQ=True)
    assert b["MB_ERROR"] and b["MB_STATUS"] == 0x8189  # no such DATA_ADDR (S7 manual)


def test_n03_sends_a_loaded_write_only_on_a_free_bus_and_a_stop_first(tags):
    from networks.n03_05_send_logic import SendWrite

    b = Bench(tags, SendWrite())
    loaded = dict(Write_Request=True, Write_Addr=NFO_SMODE, Write_Len=1, Write_Data0=NFO_RUN_INPUT, Write_Data1=7,
                  Write_Kind=RUN)
    for blocker in (dict(Bus_Owner=1), dict(MB_BUSY=True), dict(Req_Stop=True)):
        b.scan(**loaded, **{"Bus_Owner": 0, "MB_BUSY": False, "Req_Stop": False, **blocker})
        assert not b["MB_REQ"], blocker
    b.scan(Req_Stop=False)
    assert b["MB_REQ"] and b["Bus_Owner"] == 2 and b["MB_MODE"] == 1
    assert (b["MB_DATA_ADDR"], b["MB_DATA_LEN"], b["MB_Data0"], b["MB_Data1"]) == (NFO_SMODE, 1, NFO_RUN_INPUT, 7)
    b.scan(MB_REQ=False, Bus_Owner=0, Req_Stop=True, Write_Kind=STOP)
    assert b["MB_REQ"]  # the stop itself is not held back


def test_n06_14_read_the_nine_parameters_in_turn_and_decode_them(tags, nfo):
    from networks.n02_modbus_master import ModbusMaster
    from networks.n06_14_receive_cycle import receive_cycle

    line = Line()
    b = Bench(tags, ModbusMaster(line.port), *receive_cycle(nfo))
    line.drive.mode, line.drive.output_hz, line.drive.operating_ns = NFO_BUS, 33.5, 2 * 3_600_000_000_000
    for _ in range(150):
        b.scan()
    adis = (34, 35, 125, 195, 120, 121, 122, 22, 39)   # SPEC §4: the nine values of networks 6-14
    reads = [addr for fc, addr in line.frames if fc == 3]
    assert reads[:18] == [40001 + 0x020C + 4 * adi for adi in adis] * 2
    assert b["Drive_Mode"] == NFO_BUS and b["Drive_Bus_Standby"]
    assert b["Drive_Output_Hz"] == pytest.approx(33.5) and b["Drive_Operating_h"] == pytest.approx(2.0)
    b.scan(Write_Pending=True)
    n = len(line.frames)
    for _ in range(10):
        b.scan()
    assert len(line.frames) <= n + 1  # a waiting write holds the cycle back (only the read in flight ends)


# --- what a profile may lack, and the details of loading and acknowledging ---

def test_n16_speed_is_the_active_steps_preset_or_its_frequency_on_the_setpoint(tags, nfo):
    from dataclasses import replace

    for step in (1, 2):
        b = Bench(tags, WriteCommands(nfo))
        b.scan(Step1_Preset=2, Step2_Preset=5, Step_Number=step, Req_Speed=True)
        assert (b["Write_Kind"], b["Write_Addr"], b["Write_Data0"]) == (SPEED, 40001 + 0x020C + 4 * 147,
                                                                        (2, 5)[step - 1])
    # No preset-select register: the preset's frequency goes to the bus setpoint (ADI 124, Hz x 10).
    b = Bench(tags, WriteCommands(replace(nfo, preset_select=None)))
    b.scan(Step1_Preset=3, Preset3_Hz=26.8, Step_Number=1, Req_Speed=True)
    assert (b["Write_Addr"], b["Write_Data0"]) == (40001 + 0x020C + 4 * 124, 268)


def test_n16_a_write_the_drive_has_no_register_for_is_skipped_in_the_same_scan(tags, nfo):
    from dataclasses import replace

    b = Bench(tags, WriteCommands(replace(nfo, fault_reset=None)))
    b.scan(Req_Fault_Reset=True, Req_Run=True)
    assert b["Write_Request"] and b["Write_Kind"] == RUN and not b["Req_Fault_Reset"]


def test_n16_two_word_values_fill_both_data_words(nfo):
    from rig.profile import Role
    from networks.drive_map import Param

    from networks.n16_write_commands import encoder, load

    profile = nfo.profile
    wide = Param(profile.field(Role.current_a), 40001)  # SINT32, mA
    assert encoder(wide)(-2.5) == {"W0": 0xFFFF, "W1": (-2500) & 0xFFFF}
    boxes = {b.outs.get("OUT1"): b.pins.get("IN") for b in load(INIT, nfo.mode, 3) if getattr(b, "outs", None)}
    assert (boxes["Write_Len"].value, boxes["Write_Data0"].value, boxes["Write_Data1"].value) == (1, 3, 0)


def test_n04_acknowledges_each_preset_at_its_own_registers_resolution(tags, nfo):
    from dataclasses import replace

    coarse = DriveMap.from_profile(load_profile("nfo-sinus-hz10")).presets  # the Hz x 10 variant
    drive = replace(nfo, presets=(nfo.presets[0], *coarse[1:]))              # preset 1 at 0.01 Hz
    b = Bench(tags, WriteDone(drive))
    for k in range(1, 8):
        b.scan(Bus_Owner=2, MB_DONE=True, Write_Kind=10 + k, Write_Request=True, **{f"Preset{k}_Hz_New": 24.16})
        assert b[f"Preset{k}_Hz"] == pytest.approx(24.16 if k == 1 else 24.2, abs=1e-4), k


def test_n04_without_a_fault_reset_register_initialising_clears_the_fault(tags, nfo):
    from dataclasses import replace

    b = Bench(tags, WriteDone(replace(nfo, fault_reset=None)))
    b.scan(Bus_Owner=2, MB_DONE=True, Write_Kind=RUN, Write_Request=True, Drive_Fault=True)
    assert b["Drive_Fault"]
    b.scan(Bus_Owner=2, MB_DONE=True, Write_Kind=INIT, Write_Request=True)
    assert not b["Drive_Fault"] and not b["Req_Fault_Reset"]


def test_n15_counts_saturate_and_a_comm_fault_drops_bus_standby(tags):
    b = Bench(tags, CommSupervision())
    b.scan(MB_ERROR=True, MB_STATUS=0x8380, Comm_Error_Count=32766, Drive_Bus_Standby=True)
    assert b["Comm_Fault"] and not b["Drive_Bus_Standby"]
    b.scan(MB_ERROR=True)
    b.scan(MB_ERROR=True)
    assert b["Comm_Error_Count"] == 32767 and b.cpu.mode == "RUN"


def test_n20_a_restart_at_the_limit_is_no_longer_complete(tags):
    b = Bench(tags, RestartRule())
    b.scan(Program_Completed=True)
    b.scan(Start_Button=True, Program_Mode=True, Count_Limit_Reached=True)
    assert not b["Program_Completed"]


def test_n17_a_stop_holds_back_the_next_read_until_network_16_has_loaded_it(tags, nfo):
    """Networks 6-14 run before 16: the stop's Write_Pending keeps a read from starting in the scan between."""
    from networks.n06_14_receive_cycle import receive_cycle

    b = Bench(tags, *receive_cycle(nfo), StopRequest())
    b.scan(Bus_Owner=1, Read_Step=0, Stop_Button=True)  # a read in flight; the stop rises
    assert b["Write_Pending"] and b["Req_Stop"]
    b.scan(Bus_Owner=0)  # the read has ended; network 16 has not loaded the stop yet
    assert not b["MB_REQ"] and b["Bus_Owner"] == 0


def test_n17_the_stop_count_saturates(tags):
    b = Bench(tags, StopRequest())
    b.scan(Stop_Count=32767, Stop_Button=True)
    assert b["Stop_Count"] == 32767 and b.cpu.mode == "RUN"


def test_n16_buttons_set_the_control_place_and_the_first_step(tags, nfo):
    b = Bench(tags, WriteCommands(nfo))
    b.scan(Program_Button=True, Manual_Mode=True)
    assert b["Program_Mode"] and not b["Manual_Mode"]
    b.scan(Program_Button=False, Manual_Button=True, Program_Active=True)
    assert b["Manual_Mode"] and not b["Program_Mode"] and not b["Program_Active"] and b["Req_Manual"]
    b.scan(Manual_Button=False, Program_Button=True, Step_Number=0, Cycle_Number=0)
    b.scan(Program_Button=False, Start_Button=True)
    assert (b["Step_Number"], b["Cycle_Number"], b["Step_Trigger"]) == (1, 1, True)
    for k in range(1, 8):
        b.scan(**{f"Preset{k}_Write": True})
        assert b[f"Req_Preset{k}"] or b["Write_Kind"] == 10 + k, k


def test_n16_the_cyclic_program_waits_while_the_program_is_not_active(tags, nfo):
    b = Bench(tags, WriteCommands(nfo))
    b.scan(Step1_Rotations=5, Steps_In_Program=2, Cycles_In_Program=1, Step_Number=1, Cycle_Number=1,
           Step_Rotations=9, Program_Active=False)
    assert b["Step_Number"] == 1 and not b["Req_Speed"]


def test_n23_an_empty_step_table_wants_no_speed(tags):
    b = Bench(tags, SpeedCalc(), TimeRemaining())
    b.scan(Step1_Preset=0, Step_Number=0, Count_Limit=10)
    assert (b["Drum_Hz_Wanted"], b["Speed_Wanted_kmh"], b["Time_Remaining_s"]) == (0.0, 0.0, 0.0)
    assert b.cpu.mode == "RUN"


@pytest.mark.parametrize("raw,fault", [(-2701, True), (-2700, False), (13720, False), (13721, True)])
def test_n27_the_type_k_range_includes_its_ends(tags, raw, fault):
    b = Bench(tags, ReadThermocouples(), ThermocoupleFaults())
    b.scan(TC1_Raw=raw, TC1_Active=True)
    assert b["TC1_Fault"] == fault and b["Stop_TC_Fault"] == fault


@pytest.mark.parametrize("fan", [False, True])
def test_n28_cooling_holds_down_to_exactly_1_degree_below_the_limit(tags, fan):
    b = Bench(tags, ReadThermocouples(), CoolingControl(), CoolingRelays())
    b.scan(Cooling_Limit=40.0, Cooling_On=True, Cooling_Method=fan, TC1_Raw=400)
    assert not b["Cooling_Demand"]  # at the limit: not above it
    for raw, on in ((401, True), (395, True), (390, True), (389, False), (400, False)):
        b.scan(TC1_Raw=raw)
        assert b["Cooling_Demand"] == on, raw
        assert (b["Air_Valve"], b["Fan_Outlet"]) == (on and not fan, on and fan)


def test_n16_each_preset_goes_to_its_own_register(tags, nfo):
    b = Bench(tags, WriteCommands(nfo))
    for k in range(1, 8):
        b.scan(**{f"Req_Preset{k}": True, f"Preset{k}_Hz_New": 20.0 + k}, Write_Request=False)
        assert (b["Write_Kind"], b["Write_Addr"]) == (10 + k, 40001 + 0x020C + 4 * (139 + k)), k  # ADI 140..146
