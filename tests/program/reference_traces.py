"""Reference traces: the program's behaviour, recorded so that a refactoring can show it changed nothing.

Each case is one `camdrum run` with a JSON Lines trace: a shipped program on either plant,
or a seeded random action script (buttons, HMI writes, thermocouple readings, wire breaks, a
silent drive, a cut cable) on the demo. A case's fingerprint is the SHA-256 of every trace
record as canonical JSON (keys sorted; the header's tag-file path left out) and the summary
(wall time, file paths and trace size left out). The cases run through the `camdrum` command beside the
running Python, so that one recorder serves any commit, before and after a change.

    python tests/program/reference_traces.py record tests/program/reference   # after a deliberate change
    python tests/program/reference_traces.py check tests/program/reference

A deliberate change of behaviour is recorded again in the same commit, and its diff says so.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import random
import subprocess
import sys
import tempfile
from pathlib import Path

import zstandard

PROGRAM_CASES = [(p, plant, seconds) for p, seconds in
                 (("demo", None), ("front_fork", 60), ("cyclic_multispeed", 60), ("bench_10k", 40))
                 for plant in ("standin", "suspension")]
RANDOM_SEEDS = range(8)
BUTTONS = ("Start", "Stop", "Reset", "Init", "Program")
SUMMARY_NOISE = ("wall_time_s", "path", "bytes")
"""Summary keys that depend on the machine or the folder (a trace's size holds its tag file's path)."""
SUMMARY_ADDED = ("ended_by", "time_limit")
"""Summary keys added after the recording (what ended the run, and its time limit): said in addition to
what the recorded summary holds, they change no behaviour, so the comparison leaves them out."""


def _camdrum() -> str:
    return str(Path(sys.executable).with_name("camdrum"))


def random_script(seed: int) -> str:
    """A seeded action script: the default start, then ten events over 20 s (YAML, `--actions`)."""
    rng = random.Random(seed)
    lines = ["actions:", "  - {at: 0.1s, press: Init_Button}", "  - {at: 0.4s, press: Program_Button}",
             "  - {at: 0.7s, set: {TC1_Active: true, TC2_Active: true, TC1_Upper: 60, TC2_Upper: 60}}",
             "  - {at: 1.0s, press: Start_Button}"]
    t = 1.0
    for _ in range(10):
        t += rng.uniform(0.3, 2.5)
        kind = rng.choice(("press", "thermocouple", "break", "set", "silence", "cut", "restore"))
        tc = f"TC{rng.randint(1, 4)}"
        what = {
            "press": f"press: {rng.choice(BUTTONS)}_Button",
            "thermocouple": f"thermocouple: {{{tc}: {rng.uniform(0, 120):.1f}}}, for: {rng.uniform(0.5, 4):.1f}s",
            "break": f"break: {tc}, for: {rng.uniform(0.5, 3):.1f}s",
            "set": f"set: {{{tc}_Active: {str(rng.random() < 0.5).lower()}}}",
            "silence": f"silence: drive, for: {rng.uniform(0.2, 4):.1f}s",
            "cut": f"cut: cable, for: {rng.uniform(0.2, 3):.1f}s",
            "restore": f"restore: {tc}",
        }[kind]
        lines.append(f"  - {{at: {t:.2f}s, {what}}}")
    return "\n".join(lines) + "\n"


def cases() -> dict[str, list[str]]:
    """Case name -> `camdrum run` arguments (without the trace and summary paths)."""
    out = {}
    for program, plant, seconds in PROGRAM_CASES:
        args = [program, "--plant", plant] + (["--timeout", str(seconds)] if seconds else [])
        out[f"{program}-{plant}"] = args
    for seed in RANDOM_SEEDS:
        out[f"random{seed}-{'standin' if seed % 2 else 'suspension'}"] = [
            "demo", "--plant", "standin" if seed % 2 else "suspension", "--timeout", "30", "--actions", f"@{seed}"]
    return out


def _canonical(value) -> bytes:
    return json.dumps(value, sort_keys=True, separators=(",", ":")).encode()


def _scrub(summary):
    if isinstance(summary, dict):
        return {k: _scrub(v) for k, v in summary.items() if k not in SUMMARY_NOISE + SUMMARY_ADDED}
    if isinstance(summary, list):
        return [_scrub(v) for v in summary]
    return summary


def fingerprint(args: list[str], work: Path) -> dict:
    """Run one case in `work` and return its fingerprint: record digests and the summary's."""
    args = list(args)
    if "--actions" in args:
        k = args.index("--actions") + 1
        script = work / "actions.yaml"
        script.write_text(random_script(int(args[k][1:])))
        args[k] = str(script)
    trace, summary = work / "trace.jsonl", work / "summary.json"
    run = subprocess.run([_camdrum(), "run", *args, "-q", "--trace", str(trace), "--json", str(summary)],
                         cwd=work, capture_output=True, text=True, timeout=600)
    if not summary.exists():
        raise RuntimeError(f"camdrum run {' '.join(args)} wrote no summary (exit {run.returncode}):\n{run.stderr}")
    records = []
    with trace.open() as f:
        for line in f:
            record = json.loads(line)
            if record.get("kind") == "header":
                record.pop("tags_file", None)
            records.append(hashlib.sha256(_canonical(record)).hexdigest()[:16])
    scrubbed = _scrub(json.loads(summary.read_text()))
    return {"exit": run.returncode, "records": records, "summary_json": scrubbed}


def _path(folder: Path, name: str) -> Path:
    return folder / f"{name}.json.zst"


def load(folder: Path, name: str) -> dict:
    return json.loads(zstandard.ZstdDecompressor().decompress(_path(folder, name).read_bytes()))


def first_difference(expected: dict, got: dict) -> str | None:
    """None when the fingerprints agree; else where they part: the exit code, the first record, the summary."""
    if expected["exit"] != got["exit"]:
        return f"exit {got['exit']}, recorded {expected['exit']}"
    for k, (a, b) in enumerate(zip(expected["records"], got["records"])):
        if a != b:
            return f"trace record {k} differs (of {len(expected['records'])} recorded)"
    if len(expected["records"]) != len(got["records"]):
        return f"{len(got['records'])} trace records, recorded {len(expected['records'])}"
    # Scrubbed again on reading, so that noise named after a recording leaves that recording valid.
    want, have = _scrub(expected["summary_json"]), _scrub(got["summary_json"])
    if _canonical(want) != _canonical(have):
        keys = sorted(k for k in set(want) | set(have) if want.get(k) != have.get(k))
        return f"summary differs in {keys}"
    return None


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("mode", choices=("record", "check"))
    p.add_argument("folder", type=Path)
    p.add_argument("--case", action="append", help="only this case (repeatable)")
    args = p.parse_args(argv)
    args.folder.mkdir(parents=True, exist_ok=True)
    failed = 0
    for name, run_args in cases().items():
        if args.case and name not in args.case:
            continue
        with tempfile.TemporaryDirectory() as tmp:
            got = fingerprint(run_args, Path(tmp))
        if args.mode == "record":
            _path(args.folder, name).write_bytes(zstandard.ZstdCompressor(level=19).compress(_canonical(got)))
            print(f"{name}: {len(got['records'])} records, exit {got['exit']}")
        else:
            diff = first_difference(load(args.folder, name), got)
            failed += diff is not None
            print(f"{name}: {'identical' if diff is None else diff}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
