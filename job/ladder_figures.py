"""The networks' LAD drawings for docs/program.md: ``python -m job.ladder_figures docs/img/ladder``.

One SVG per network (networks 6-14 are one drawing: the nine read steps differ only
in their constants), drawn from the declarations with the nfo-sinus profile's
registers, and one with program status: network 22 half-way through its pulse.
"""
from __future__ import annotations

import sys
from pathlib import Path

from plc.ladder.status import Overlay, evaluate
from plc.ladder.svg import render_network


def write(out: Path) -> list[Path]:
    from job.session import build_session
    from networks.program import program_factory, tags_path
    from plc.tags import TagTable

    out.mkdir(parents=True, exist_ok=True)
    tags = TagTable.load(tags_path())
    program = program_factory()()
    written = []
    for net in program.networks:
        if 7 <= net.number <= 14:
            continue
        name = "n06_14.svg" if net.number == 6 else f"n{net.number:02d}.svg"
        path = out / name
        path.write_text(render_network(net, tags))
        written.append(path)
    s = build_session("demo", plant="standin")
    s.run_for(0.95)                       # the start was pressed at 0.7 s: network 22's pulse runs
    net = s.cpu.program.networks[21]
    path = out / "n22_status.svg"
    path.write_text(render_network(net, s.cpu.tags, evaluate(net, Overlay(s.cpu.read, s.cpu.now_ns))))
    s.close()
    return written + [path]


if __name__ == "__main__":
    for p in write(Path(sys.argv[1] if len(sys.argv) > 1 else "docs/img/ladder")):
        print(p)
