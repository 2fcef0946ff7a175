"""`camdrum bench peers`: the peer program on our ladder runtime, pyrung and awlsim, side by side.

20,000 scans at a virtual 10 ms on each: the median wall time per scan, the ratio of
each peer's to ours, and, scan by scan, the signals on which a peer disagrees with
ours (motor, trips, latches, timers, counters). awlsim's Cython core runs in a
child process (it is chosen by AWLSIM_CYTHON when awlsim is first imported), when
it is built; else it is reported as not available, with the reason.
Target: ours <= 10 us a scan, ahead of every peer.
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import os
import statistics
import subprocess
import sys

from plc.ladder.peers.program import SCANS, SIGNALS, run_ours, stimulus

TARGET_US = 10.0


def _median_us(times: list[int]) -> float:
    return round(statistics.median(times) / 1e3, 2)


def _disagreements(ours: list[tuple], theirs: list[tuple]) -> dict[str, int]:
    out = {}
    for i, name in enumerate(SIGNALS):
        n = sum(1 for a, b in zip(ours, theirs) if a[i] != b[i])
        if n:
            out[name] = n
    return out


def _peer(name: str, inputs, ours_rows) -> dict:
    try:
        if name == "pyrung":
            from plc.ladder.peers import pyrung_peer as peer
        else:
            from plc.ladder.peers import awlsim_peer as peer
        rows, _ = peer.run(inputs)
        _, times = peer.run(inputs, timed=True)
    except ImportError as exc:
        return {"available": False, "why": f"{exc} (pip install '.[peers]')"}
    return {"available": True, "us_per_scan": _median_us(times), "disagreeing_scans": _disagreements(ours_rows, rows)}


def _awlsim_cython(scans: int) -> dict:
    """awlsim's Cython core in a child process: only the speed (its clock is bound in C to the wall clock)."""
    code = ("import json, statistics, sys; from plc.ladder.peers import awlsim_peer as p; "
            "from plc.ladder.peers.program import stimulus; "
            f"_, t = p.run(stimulus({scans}), timed=True); print(json.dumps(statistics.median(t)))")
    if importlib.util.find_spec("awlsim_cython") is None:
        return {"available": False, "why": "awlsim's Cython core is not built here (the PyPI wheel has none; "
                                           "docs/runtime.md says how to build it): not measured"}
    env = {**os.environ, "AWLSIM_CYTHON": "2"}
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    if r.returncode != 0:
        last = (r.stderr.strip().splitlines() or ["no output"])[-1]
        return {"available": False, "why": f"the Cython core does not import here: {last}"}
    return {"available": True, "us_per_scan": round(json.loads(r.stdout) / 1e3, 2),
            "note": "timers on the wall clock: speed only, not compared"}


def measure(scans: int = SCANS) -> dict:
    inputs = stimulus(scans)
    ours_rows, _ = run_ours(inputs)
    _, times = run_ours(inputs, timed=True)
    ours = _median_us(times)
    peers = {"pyrung": _peer("pyrung", inputs, ours_rows), "awlsim": _peer("awlsim", inputs, ours_rows),
             "awlsim_cython": _awlsim_cython(scans)}
    result = {"scans": scans, "cycle_ms": 10, "ours_us_per_scan": ours}
    for name, p in peers.items():
        if p.get("available"):
            result[f"{name}_us_per_scan"] = p["us_per_scan"]
            result[f"{name}_ratio"] = round(p["us_per_scan"] / ours, 1)
            if "disagreeing_scans" in p:
                result[f"{name}_disagreeing_scans"] = p["disagreeing_scans"]
            if "note" in p:
                result[f"{name}_note"] = p["note"]
        else:
            result[f"{name}_us_per_scan"] = None
            result[f"{name}_why"] = p["why"]
    fastest_peer = min((p["us_per_scan"] for p in peers.values() if p.get("available")), default=None)
    result["peers_not_measured"] = [name for name, p in peers.items() if not p.get("available")]
    result["targets"] = {"ours_us_per_scan": TARGET_US}
    # Said of the peers measured only: `peers_not_measured` lists the others.
    result["targets_met"] = {"ours_us_per_scan": ours <= TARGET_US,
                             "ahead_of_every_measured_peer": fastest_peer is None or ours < fastest_peer}
    return result


def main(argv: list[str]) -> int:
    from plc.bench import print_figures

    parser = argparse.ArgumentParser(prog="camdrum bench peers", description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--scans", type=int, default=SCANS, help=f"scans per runtime (default {SCANS})")
    args = parser.parse_args(argv)
    if args.scans < 1:
        print("camdrum bench peers: --scans: expected a positive number of scans", file=sys.stderr)
        return 2
    print_figures(measure(args.scans), args.json)
    return 0
