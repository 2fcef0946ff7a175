"""The trace's figures for `camdrum bench runtime`: bytes per scan, and opening and seeking 10M scans.

They need the bench program (`networks`) and the browser replay (`hmi`), so they live
here, above the program, and `camdrum bench runtime` merges them into the runtime's figures.

- `bytes_per_scan`: `camdrum run bench_10k`'s program with the suspension plant, traced
  to a compact trace; the frames of steady running (after the first `settle` scans)
  give bytes per scan, keyframes included.
- `open_and_seek`: a trace of 10 million scans made from those steady frames (each
  copy's keyframe moved on in scan and time, then written whole with
  `CompactTraceWriter.append_frame`), opened by the browser replay's `hmi.replay.Replay`,
  then seeks to random times and scan numbers, each one what the time slider (or the
  scan box) does: find the frame, index it, and build the view of the step there. Measured in a fresh process set up
  as `camdrum replay` is (imports, then `gc.freeze()`), not in this one, whose heap
  holds the whole bench. The trace is deleted afterwards.
"""
from __future__ import annotations

import gc
import json
import random
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import msgpack
import zstandard

from plc.trace_segments import FRAME_HEADER, CompactTraceReader, CompactTraceWriter


def bytes_per_scan(directory: Path, scans: int, settle: int) -> tuple[float, Path]:
    """Trace bench_10k for `scans` scans; bytes per scan over the frames after `settle` scans."""
    from job.session import build_session

    path = directory / "bench_10k"
    session = build_session("bench_10k", trace=CompactTraceWriter(path))
    try:
        session.start()
        while session.cpu.scan_count < scans and session.cpu.mode == "RUN":
            session.step()
    finally:
        session.cpu.close()
        session.close()
    frames = CompactTraceReader(path).frames
    steady = frames[(frames["first"] >= settle) & (frames["count"] == frames["count"].max())]
    return float(steady["length"].sum() / steady["count"].sum()), path


def _templates(path: Path, settle: int) -> list[tuple[dict[str, Any], bytes, int, int, int]]:
    """The steady frames of a trace: (keyframe, packed records, records, first t, last t)."""
    reader = CompactTraceReader(path)
    out = []
    for i, row in enumerate(reader.frames):
        if row["first"] < settle or row["count"] != reader.frames["count"].max():
            continue
        seg = path / f"seg-{int(reader._seg_of[i]):08d}.zst"
        data = seg.read_bytes()[int(row["offset"]) + FRAME_HEADER.size:int(row["offset"] + row["length"])]
        raw = zstandard.ZstdDecompressor().decompressobj().decompress(data)
        unpacker = msgpack.Unpacker(raw=False)
        unpacker.feed(raw)
        key = next(unpacker)
        out.append((key, raw[unpacker.tell():], int(row["count"]), int(row["t0"]), int(row["t1"])))
    return out


def synthetic_trace(path: Path, header: dict[str, Any], templates: list, scans: int) -> None:
    """A compact trace of `scans` scans: the template frames over and over, moved on in scan and time."""
    first_key = templates[0][0]
    period_ns = templates[-1][4] - templates[0][3] + (templates[0][4] - templates[0][3]) // max(1, templates[0][2] - 1)
    period_scans = sum(t[2] for t in templates)
    writer = CompactTraceWriter(path, segment_bytes=8 << 20)
    writer.write(header)
    done, lap = 0, 0
    while done < scans:
        for key, packed, count, t0, t1 in templates:
            shift_scan, shift_t = lap * period_scans, lap * period_ns
            moved = {**key, "scan": key["scan"] - first_key["scan"] + shift_scan,
                     "t_ns": key["t_ns"] - templates[0][3] + shift_t}
            writer.append_frame(moved, packed, count, t0 - templates[0][3] + shift_t, t1 - templates[0][3] + shift_t)
            done += count
            if done >= scans:
                break
        lap += 1
    writer.close()


def open_and_seek(directory: Path, source: Path, settle: int, scans: int = 10_000_000,
                  seeks: int = 30) -> dict[str, Any]:
    header = {k: v for k, v in CompactTraceReader(source).header.items() if k != "container"}
    path = directory / "synthetic_10M"
    t = time.perf_counter()
    synthetic_trace(path, header, _templates(source, settle), scans)
    generate_s = time.perf_counter() - t
    size = sum(f.stat().st_size for f in path.iterdir())
    try:
        done = subprocess.run([sys.executable, "-m", "hmi.replay_bench", str(path), str(seeks)],
                              capture_output=True, text=True, timeout=600, check=True)
    finally:
        shutil.rmtree(path)
    figures = json.loads(done.stdout)
    return {**figures, "replay_10M_mb": round(size / 1e6, 1), "replay_10M_generate_s": round(generate_s, 1)}


def seek_figures(path: str, seeks: int) -> dict[str, Any]:
    """Open the trace at `path` as `camdrum replay` does, then time `seeks` jumps to random times."""
    from hmi.replay import Replay

    gc.freeze()
    t = time.perf_counter()
    replay = Replay.load(path)
    replay.view(replay.first_step())
    open_s = time.perf_counter() - t
    rng = random.Random(16)
    last_scan = int(replay.reader.frames["scan"][-1])
    times = []
    for k in range(seeks):                          # by time (the slider) and by scan number, in turn
        when, scan = rng.randrange(replay.t0_ns, replay.t1_ns), rng.randrange(1, last_scan)
        t = time.perf_counter()
        replay.view(replay.seek_time(when) if k % 2 == 0 else replay.seek_scan(scan))
        times.append(time.perf_counter() - t)
    return {"replay_open_s_10M": round(open_s, 3), "replay_seek_ms_10M": round(max(times) * 1e3, 1),
            "replay_seek_ms_10M_median": round(statistics.median(times) * 1e3, 1),
            "replay_10M_records": replay.end_record - replay.first_record}


def measure(quick: bool = False) -> dict[str, Any]:
    scans, settle = (3000, 1000) if quick else (6000, 2000)
    with tempfile.TemporaryDirectory() as tmp:
        per_scan, source = bytes_per_scan(Path(tmp), scans, settle)
        figures = {"trace_bytes_per_scan": round(per_scan, 1), "trace_bytes_scans": scans}
        figures.update(open_and_seek(Path(tmp), source, settle, scans=1_000_000 if quick else 10_000_000))
    return figures


def plot_sizes(out: Path, scans: int = 6000, every: int = 200) -> None:
    """docs/img/trace_size.png: bytes on disk over a bench_10k run, JSON Lines against compact, bounded or not."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from job.session import build_session
    from plc.trace import TraceWriter

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        writers = {"JSON Lines": TraceWriter(tmp / "t.jsonl"), "compact": CompactTraceWriter(tmp / "c"),
                   "compact, --trace-max 64k": CompactTraceWriter(tmp / "b", max_bytes=64 << 10)}
        sizes: dict[str, list[float]] = {name: [] for name in writers}
        points = []

        class Tee:
            def write(self, record):
                for w in writers.values():
                    w.write(record)

            def close(self):
                for w in writers.values():
                    w.close()

        session = build_session("bench_10k", trace=Tee())
        session.start()
        while session.cpu.scan_count < scans:
            session.step()
            if session.cpu.scan_count % every == 0:
                points.append(session.cpu.scan_count)
                for name, w in writers.items():
                    files = [w.path] if w.path.is_file() else list(w.path.iterdir())
                    sizes[name].append(sum(f.stat().st_size for f in files) / 1e6)
        session.close()
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for name, ys in sizes.items():
        ax.plot(points, ys, label=name)
    ax.set_yscale("log")
    ax.set_xlabel("scans of bench_10k (10 ms each)")
    ax.set_ylabel("trace on disk [MB]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    if sys.argv[1] == "figure":
        plot_sizes(Path(sys.argv[2]))
    else:
        print(json.dumps(seek_figures(sys.argv[1], int(sys.argv[2]))))
