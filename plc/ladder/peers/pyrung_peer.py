"""The peer program in pyrung (ladder in Python, a fixed-step clock): `PLC.step()` once per scan.

pyrung has no pulse timer; the TP is what a pyrung user writes for one: a latch on
Start's rising edge, a TON on it, and the latch reset when the TON is done.
Its counters count every scan the rung is true, so their rungs take `rise()`.
"""
from __future__ import annotations

import time

from plc.ladder.peers.program import ARM, CYCLE_MS, HIGH, LOW, SIGNALS, Inputs


def build():
    from pyrung import PLC, Bool, Counter, Int, Or, Program, Rung, Timer, count_up, latch, on_delay, out, reset, rise

    temp = [Int(f"Temp{n}") for n in range(1, 5)]
    armed = [Bool(f"Armed{n}") for n in range(1, 5)]
    trips = [Bool(f"Trip{n}") for n in range(1, 5)]
    start, stop, part, rst = Bool("Start"), Bool("Stop"), Bool("PartA"), Bool("Reset")
    motor, trip = Bool("Motor"), Bool("Trip")
    up, horn, idle, lamp, batch, pulse = (Bool(x) for x in ("UpToSpeed", "Horn", "Idle", "StartLamp", "BatchDone",
                                                            "Pulse"))
    t_up, t_horn, t_idle, t_lamp = (Timer.clone(x) for x in ("UpT", "HornT", "IdleT", "LampT"))
    c_parts, c_starts = Counter.clone("PartsC"), Counter.clone("StartsC")
    with Program(strict=False) as logic:     # a loop builds the four thermometers
        for n in range(4):
            with Rung(temp[n] >= ARM):
                latch(armed[n])
            with Rung(armed[n], Or(temp[n] < LOW, temp[n] > HIGH)):
                latch(trips[n])
            with Rung(rst):
                reset(armed[n])
                reset(trips[n])
        with Rung(Or(*trips)):
            out(trip)
        with Rung(Or(start, motor), ~stop, ~trip):
            out(motor)
        with Rung(motor):
            on_delay(t_up, 500)
        with Rung(t_up.Done):
            out(up)
        with Rung(trip):
            on_delay(t_horn, 200)
        with Rung(t_horn.Done):
            out(horn)
        with Rung(~motor):
            on_delay(t_idle, 1000)
        with Rung(t_idle.Done):
            out(idle)
        with Rung(rise(start), ~pulse):
            latch(pulse)
        with Rung(pulse):
            on_delay(t_lamp, 300)
        with Rung(pulse, ~t_lamp.Done):
            out(lamp)
        with Rung(t_lamp.Done):
            reset(pulse)
        with Rung(rise(part)):
            count_up(c_parts, 5).reset(rst)
        with Rung(c_parts.Done):
            out(batch)
        with Rung(rise(motor)):
            count_up(c_starts, 100).reset(rst)
    plc = PLC(logic, dt=CYCLE_MS / 1000)
    names = {s: s for s in SIGNALS} | {"Parts": "PartsC_Acc", "Starts": "StartsC_Acc"}
    return plc, names


def run(inputs: list[Inputs], timed: bool = False):
    plc, names = build()
    rows, times, clock = [], [], time.perf_counter_ns
    for x in inputs:
        patch = {"Start": x.start, "Stop": x.stop, "PartA": x.part, "Reset": x.reset,
                 **{f"Temp{n + 1}": t for n, t in enumerate(x.temps)}}
        if timed:
            t = clock()
            plc.patch(patch)
            plc.step()
            times.append(clock() - t)
        else:
            plc.patch(patch)
            state = plc.step()
            tags = state.tags
            rows.append(tuple(tags.get(names[s]) for s in SIGNALS))
    return rows, times
