"""The ladder networks against the Python modules they replace: the same run, trace record by record.

`Twin` builds two sessions that differ only in their networks (the ladder program,
and `build_legacy_program`), each tracing into memory, and drives them in
lockstep: the same actions, temperatures, wire breaks and cable cuts at the same
scans. After every scan the new trace records of both are compared as canonical
JSON (keys sorted: the order in which one network reads its tags is not part of
what a trace means, and a compact trace does not keep it either); the first one
that differs is kept with its scan and network.

``python -m networks.legacy.equivalence`` prints the equivalence run: every
shipped test program, and seeded random action sequences drawn from the events
the interlock properties use.
"""
from __future__ import annotations

import argparse
import json
import random
import sys
from dataclasses import dataclass
from unittest import mock

from plc.trace import TraceWriter

EVENT_KINDS = ("press", "temp", "wire_break", "restore", "active", "cooling", "offline", "restart_near_limit",
               "refuse_write")
BUTTONS = ("Start_Button", "Stop_Button", "Reset_Button", "Init_Button", "Test_Air", "Test_Fan")


@dataclass
class Difference:
    scan: int
    network: object
    legacy: dict
    ladder: dict

    def __str__(self) -> str:
        return f"scan {self.scan}, network {self.network}: legacy {self.legacy} / ladder {self.ladder}"


def _canonical(record: dict) -> str:
    return json.dumps(record, sort_keys=True, default=repr)


def _first_network_difference(a: dict, b: dict):
    nets_a = {n["n"]: n for n in a.get("networks", [])}
    nets_b = {n["n"]: n for n in b.get("networks", [])}
    for n in sorted(set(nets_a) | set(nets_b), key=str):
        if _canonical(nets_a.get(n, {})) != _canonical(nets_b.get(n, {})):
            return n, nets_a.get(n, {}), nets_b.get(n, {})
    return None, a, b


class Twin:
    """Two sessions, legacy and ladder, built alike and stepped together; their traces compared."""

    def __init__(self, program, **session_kw) -> None:
        from networks import main_job
        from networks.legacy import build_legacy_program

        session_kw.setdefault("actions", [])
        self.writers = (TraceWriter(None), TraceWriter(None))
        self.legacy = self._build(main_job, program, self.writers[0], session_kw, build_legacy_program)
        self.ladder = self._build(main_job, program, self.writers[1], session_kw, None)
        self.scans = 0
        self.difference: Difference | None = None

    @staticmethod
    def _build(main_job, program, writer, kw, builder):
        if builder is None:
            return main_job.build_session(program, trace=writer, **kw)
        with mock.patch.object(main_job, "build_program", builder):
            return main_job.build_session(program, trace=writer, **kw)

    @property
    def both(self):
        return self.legacy, self.ladder

    @property
    def cpu(self):
        return self.ladder.cpu

    def compare(self) -> bool:
        """Compare the records written since the last call; False (and `difference` set) on the first mismatch."""
        a, b = (w.records for w in self.writers)
        for ra, rb in zip(a, b):
            if _canonical(ra) != _canonical(rb):
                network, na, nb = _first_network_difference(ra, rb)
                self.difference = Difference(ra.get("scan", 0), network, na, nb)
                return False
            if ra.get("kind") == "scan":
                self.scans += 1
        if len(a) != len(b):
            self.difference = Difference(self.scans, None, {"records": len(a)}, {"records": len(b)})
            return False
        a.clear()
        b.clear()
        return True

    def step(self) -> bool:
        for s in self.both:
            s.step()
        return self.compare()

    def run_for(self, seconds: float) -> bool:
        end = self.cpu.now_ns + round(seconds * 1e9)
        while self.cpu.now_ns < end and self.cpu.mode == "RUN":
            if not self.step():
                return False
        return True

    def write(self, tag: str, value) -> None:
        for s in self.both:
            s.cpu.queue_write(tag, value)

    def press(self, button: str) -> bool:
        self.write(button, True)
        ok = self.run_for(0.1)
        self.write(button, False)
        return ok and self.step()

    def start_program(self) -> bool:
        for s in self.both:
            s.start()
        self.compare()
        return (self.press("Init_Button") and self.run_for(0.3) and self.press("Program_Button")
                and self.press("Start_Button"))

    def apply(self, event: tuple) -> bool:
        """One event of the interlock properties' vocabulary, applied to both sessions."""
        kind = event[0]
        if kind == "press":
            return self.press(event[1])
        if kind == "temp":
            for s in self.both:
                s.plant.broken.discard(event[1])
                s.plant.override_c[event[1]] = event[2]
        elif kind == "wire_break":
            for s in self.both:
                s.plant.broken.add(event[1])
        elif kind == "restore":
            for s in self.both:
                s.plant.broken.discard(event[1])
                s.plant.override_c.pop(event[1], None)
        elif kind == "active":
            self.write(f"TC{event[1] + 1}_Active", event[2])
        elif kind == "cooling":
            self.write("Cooling_On", event[1])
            self.write("Cooling_Method", event[2])
            self.write("Cooling_Limit", event[3])
        elif kind == "offline":
            for s in self.both:
                s.port.link.offline = True
            ok = self.run_for(event[1])
            for s in self.both:
                s.port.link.offline = False
            return ok
        elif kind == "refuse_write":
            for s in self.both:
                s.port.link.tamper = _refuse_next_write(s.port.link)
        elif kind == "restart_near_limit":
            end = self.cpu.now_ns + 3_000_000_000
            while self.cpu.read("Rotations_Since_Reset") < self.cpu.read("Count_Limit") - event[1] \
                    and self.cpu.now_ns < end:
                if not self.step():
                    return False
            return self.press("Stop_Button") and self.press("Start_Button")
        else:
            raise ValueError(f"unknown event {event!r}")
        return True
        return True

    def close(self) -> None:
        for s in self.both:
            s.close()


def _refuse_next_write(link):
    """A tamper for the link: the next single-register write is answered with exception 03, once."""
    from drive_sim.rtu import with_crc

    def tamper(frame: bytes) -> bytes:
        if frame[1] != 6:
            return frame
        link.tamper = None
        return with_crc(bytes([frame[0], 0x86, 0x03]))
    return tamper


def run_scenario(program, scenario, cycle_ms: float = 20.0) -> Twin:
    """The interlock properties' set-up (two thermometers watching, upper limits 60 °C), then `scenario`:
    (gap in s, event) pairs; then one more second."""
    twin = Twin(program, cycle_ms=cycle_ms, plant_step_ms=cycle_ms)
    try:
        for n in range(1, 5):
            twin.write(f"TC{n}_Upper", 60.0)
            twin.write(f"TC{n}_Active", n <= 2)
        ok = twin.start_program()
        for gap, event in scenario:
            ok = ok and twin.run_for(gap) and twin.apply(event)
        ok and twin.run_for(1.0)
    finally:
        twin.close()
    return twin


def run_program(name: str, seconds: float | None = None, cycle_ms: float = 10.0) -> Twin:
    """A shipped test program with the default actions (initialise, program, start), until it completes
    and the drum stands, or `seconds` of PLC time."""
    from networks.main_job import DEFAULT_ACTIONS
    from networks.actions import parse_at

    twin = Twin(name, cycle_ms=cycle_ms, actions=[parse_at(a) for a in DEFAULT_ACTIONS])
    try:
        for s in twin.both:
            s.start()
        twin.compare()
        end = twin.cpu.now_ns + round((seconds or 1e6) * 1e9)
        while twin.cpu.now_ns < end and twin.step():
            if twin.ladder.completed and twin.ladder.drive is not None and not twin.ladder.drive.running \
                    and twin.ladder.drive.output_hz == 0:
                break
    finally:
        twin.close()
    return twin


def random_scenario(rng: random.Random) -> list[tuple[float, tuple]]:
    """A sequence like the interlock properties' SCENARIO strategy draws, from a seeded generator."""
    def event():
        kind = rng.choice(EVENT_KINDS)
        if kind == "press":
            return kind, rng.choice(BUTTONS)
        if kind == "temp":
            return kind, rng.randrange(4), rng.uniform(0, 120)
        if kind in ("wire_break", "restore"):
            return kind, rng.randrange(4)
        if kind == "active":
            return kind, rng.randrange(4), rng.random() < 0.5
        if kind == "cooling":
            return kind, rng.random() < 0.5, rng.random() < 0.5, rng.uniform(20, 60)
        if kind == "offline":
            return kind, rng.uniform(0.2, 4.5)
        if kind == "refuse_write":
            return (kind,)
        return kind, rng.randint(1, 2)
    return [(rng.uniform(0.05, 3.0), event()) for _ in range(rng.randint(3, 8))]


def main(argv: list[str] | None = None) -> int:
    from networks.program_file import TestProgram, shipped_programs

    p = argparse.ArgumentParser(prog="python -m networks.legacy.equivalence", description=__doc__.splitlines()[0])
    p.add_argument("--sequences", type=int, default=50, help="random action sequences (default 50)")
    p.add_argument("--seed", type=int, default=15)
    p.add_argument("--seconds", type=float, default=120.0,
                   help="PLC time per shipped program at most (default 120 s; demo completes in about 30)")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    rows, differences = [], 0
    for name in sorted(shipped_programs()):
        twin = run_program(name, args.seconds)
        rows.append({"run": f"program {name}", "scans": twin.scans,
                     "difference": str(twin.difference) if twin.difference else None})
    rng = random.Random(args.seed)
    prog = TestProgram(name="test", steps=[{"speed_kmh": 45, "rotations": 10}, {"speed_kmh": 25, "rotations": 5}])
    seq_scans = seq_diff = 0
    for i in range(args.sequences):
        twin = run_scenario(prog, random_scenario(rng))
        seq_scans += twin.scans
        if twin.difference is not None:
            seq_diff += 1
            rows.append({"run": f"sequence {i}", "scans": twin.scans, "difference": str(twin.difference)})
    differences = sum(1 for r in rows if r["difference"])
    report = {"programs": [r for r in rows if r["run"].startswith("program")], "sequences": args.sequences,
              "sequence_scans": seq_scans, "sequences_differing": seq_diff,
              "scans_compared": seq_scans + sum(r["scans"] for r in rows if r["run"].startswith("program")),
              "differences": differences}
    if args.json:
        print(json.dumps(report))
    else:
        for r in rows:
            print(f"{r['run']:<28} {r['scans']:>8} scans  {r['difference'] or 'identical'}")
        print(f"{args.sequences} random sequences: {seq_scans} scans, {seq_diff} differing")
        print(f"scans compared: {report['scans_compared']}, differences: {differences}")
    return 0 if differences == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
