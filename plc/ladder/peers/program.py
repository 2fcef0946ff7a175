"""The peer program: four thermometers, three TONs, a TP, two CTUs with edges, a seal-in rung.

Per thermometer n (raw Int in 0.1 °C, like an SM 1231 channel): armed once it
reads at least LOW + 1 °C, tripped once armed and outside [LOW, HIGH]; both latch
until Reset. Any trip drops the motor, which is a seal-in rung on Start and Stop.
TON 500 ms on the motor (up to speed), TON 200 ms on a trip (horn), TON 1000 ms on
the motor being off (idle); TP 300 ms on Start (start lamp); CTU on PartA's edges
(PV 5, batch done) and on the motor's starts (PV 100), both reset by Reset.

The inputs are drawn once from a seeded generator, so every runtime sees the same
20,000 scans at a virtual 10 ms.
"""
from __future__ import annotations

import random
from dataclasses import dataclass

from plc.ladder import CMP, CTU, NC, NO, OUT_RANGE, R, S, TON, TP, Coil, LadderNetwork, Parallel, Rung
from plc.tags import Tag, TagTable

LOW, HIGH = 200, 800
"""The interval [20.0, 80.0] °C in 0.1 °C."""
ARM = LOW + 10
"""Armed at LOW + 1 °C."""
CYCLE_MS = 10
SCANS = 20_000
SIGNALS = ("Motor", "Trip", "UpToSpeed", "Horn", "Idle", "StartLamp", "BatchDone",
           *(f"Armed{n}" for n in range(1, 5)), *(f"Trip{n}" for n in range(1, 5)), "Parts", "Starts")
"""What is compared, scan by scan."""


@dataclass(frozen=True)
class Inputs:
    temps: tuple[int, int, int, int]
    start: bool
    stop: bool
    part: bool
    reset: bool


def stimulus(scans: int = SCANS, seed: int = 15) -> list[Inputs]:
    """Random walks of the four temperatures through arming and trips; presses of Start, Stop and Reset;
    parts passing the sensor."""
    rng = random.Random(seed)
    temps = [150, 170, 190, 205]
    out, start, stop, reset, part, hold = [], 0, 0, 0, False, 0
    for k in range(scans):
        for i in range(4):
            # drifting towards 450 (5 °C a second at most), with a rare excursion of 45 °C either way
            drift = (450 - temps[i]) // 100 + rng.randint(-3, 3)
            jump = rng.choice((-450, 450)) if rng.random() < 1 / 25000 else 0
            temps[i] = min(1000, max(0, temps[i] + drift + jump))
        if start == 0 and rng.random() < 1 / 300:
            start = rng.randint(2, 8)
        if stop == 0 and rng.random() < 1 / 700:
            stop = rng.randint(2, 8)
        if reset == 0 and rng.random() < 1 / 1500:
            reset = 3
            temps[:] = [rng.randint(100, 190) for _ in range(4)]
        if hold == 0:
            part, hold = not part, rng.randint(2, 20)
        hold -= 1
        out.append(Inputs(tuple(temps), start > 0, stop > 0, part, reset > 0))
        start, stop, reset = max(0, start - 1), max(0, stop - 1), max(0, reset - 1)
    return out


def tags() -> TagTable:
    t = [Tag(name=f"Temp{n}", address=f"%IW{2 * (n - 1)}", type="Int") for n in range(1, 5)]
    t += [Tag(name=name, address=f"%I8.{b}", type="Bool") for b, name in enumerate(("Start", "Stop", "PartA", "Reset"))]
    t += [Tag(name=name, address=f"%Q0.{b}", type="Bool")
          for b, name in enumerate(("Motor", "UpToSpeed", "Horn", "Idle", "StartLamp", "BatchDone", "Trip"))]
    t += [Tag(name=f"Armed{n}", address=f"%M10.{n - 1}", type="Bool") for n in range(1, 5)]
    t += [Tag(name=f"Trip{n}", address=f"%M11.{n - 1}", type="Bool") for n in range(1, 5)]
    t += [Tag(name="Parts", address="%QW2", type="Int"), Tag(name="Starts", address="%QW4", type="Int")]
    return TagTable(t, file="<peer program>")


def ladder(pt_shift_ms: int = 0) -> list[LadderNetwork]:
    """The program in `plc.ladder`: one network per concern, as it would be in TIA.

    `pt_shift_ms` shortens every PT (to show that a peer's timers run one scan ahead)."""
    pt = {"up": 500 - pt_shift_ms, "horn": 200 - pt_shift_ms, "idle": 1000 - pt_shift_ms, "lamp": 300 - pt_shift_ms}
    thermometers = []
    for n in range(1, 5):
        thermometers += [
            Rung(CMP(f"Temp{n}", ">=", ARM), S(f"Armed{n}")),
            Rung(NO(f"Armed{n}"), OUT_RANGE(LOW, f"Temp{n}", HIGH), S(f"Trip{n}")),
            Rung(NO("Reset"), Parallel(R(f"Armed{n}"), R(f"Trip{n}"))),
        ]
    return [
        LadderNetwork(1, "Thermometers: arming and trips", thermometers),
        LadderNetwork(2, "Motor: seal-in", [
            Rung(Parallel(NO("Trip1"), NO("Trip2"), NO("Trip3"), NO("Trip4")), Coil("Trip")),
            Rung(Parallel(NO("Start"), NO("Motor")), NC("Stop"), NC("Trip"), Coil("Motor")),
        ]),
        LadderNetwork(3, "Timers", [
            Rung(NO("Motor"), TON("UpToSpeed_T", PT=pt["up"]), Coil("UpToSpeed")),
            Rung(NO("Trip"), TON("Horn_T", PT=pt["horn"]), Coil("Horn")),
            Rung(NC("Motor"), TON("Idle_T", PT=pt["idle"]), Coil("Idle")),
            Rung(NO("Start"), TP("Lamp_T", PT=pt["lamp"]), Coil("StartLamp")),
        ]),
        LadderNetwork(4, "Counters", [
            Rung(NO("PartA"), CTU("Parts_C", R="Reset", PV=5, CV="Parts"), Coil("BatchDone")),
            Rung(NO("Motor"), CTU("Starts_C", R="Reset", PV=100, CV="Starts")),
        ]),
    ]


def set_inputs(image: bytearray, x: Inputs) -> None:
    """The inputs into an S7 input image (%IW0..%IW6, %I8.0..%I8.3), big-endian."""
    for i, t in enumerate(x.temps):
        image[2 * i:2 * i + 2] = t.to_bytes(2, "big", signed=True)
    image[8] = x.start | x.stop << 1 | x.part << 2 | x.reset << 3


def run_ours(inputs: list[Inputs], timed: bool = False, pt_shift_ms: int = 0):
    """Run on `plc.cpu.CPU` at a virtual 10 ms; the signals per scan, and the scan times [ns] if `timed`."""
    import time

    from plc.clock import VirtualClock
    from plc.cpu import CPU
    from plc.io import MemoryIO
    from plc.program import Program

    io = MemoryIO()
    cpu = CPU(Program(ladder(pt_shift_ms)), tags(), io, VirtualClock(CYCLE_MS * 1_000_000))
    cpu.startup()
    read = cpu.read
    rows, times, clock = [], [], time.perf_counter_ns
    for x in inputs:
        set_inputs(io.inputs, x)
        if timed:
            t = clock()
            cpu.scan()
            times.append(clock() - t)
        else:
            cpu.scan()
            rows.append(tuple(read(s) for s in SIGNALS))
    return rows, times
