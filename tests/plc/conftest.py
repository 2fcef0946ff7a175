"""Shared fixtures for the runtime tests: a small tag table and a CPU factory."""
from __future__ import annotations

from types import SimpleNamespace

import pytest
from hypothesis import Phase, settings

from plc.clock import VirtualClock
from plc.config import CPUConfig
from plc.cpu import CPU
from plc.io import MemoryIO
from plc.program import Network, Program
from plc.tags import TagTable

# `mutmut run` passes --hypothesis-profile=mutmut (see tests/program/conftest.py): no shrinking.
settings.register_profile("mutmut", phases=[Phase.explicit, Phase.reuse, Phase.generate], database=None)

TAGS_YAML = """\
data_blocks:
  5: 16
tags:
  - {name: Start, address: "%I0.0", type: Bool}
  - {name: Stop_Btn, address: "%I0.1", type: Bool}
  - {name: Drum_Count, address: "%ID1000", type: DInt, unit: rev}
  - {name: Temp1, address: "%IW96", type: Int, unit: "0.1 C"}
  - {name: Lamp, address: "%Q0.0", type: Bool}
  - {name: Fan, address: "%Q0.1", type: Bool}
  - {name: Speed_Set, address: "%MD20", type: Real, access: read-write, min: 0, max: 45, unit: km/h}
  - {name: Count, address: "%MW10", type: Int, access: read-write}
  - {name: Kept, address: "%MW12", type: Int, access: read-write, retain: true}
  - {name: Edge_Mem, address: "%M14.0", type: Bool}
  - {name: Seen, address: "%M14.1", type: Bool}
  - {name: Limit, address: "%DB5.DBD0", type: DInt, access: read-write}
"""


@pytest.fixture
def tags_yaml() -> str:
    return TAGS_YAML


@pytest.fixture
def tags() -> TagTable:
    return TagTable.from_text(TAGS_YAML, "fixture_tags.yaml")


class Body(Network):
    """A network whose body is a function, for tests that need one-off logic."""

    def __init__(self, number: int, body) -> None:
        self.number, self.title, self.body = number, f"test {number}", body

    def run(self, s) -> None:
        self.body(s)


@pytest.fixture
def make_cpu(tags):
    """make_cpu(*bodies, cycle_ms=1, trace=None, **config) -> namespace(cpu, io, clock)."""

    def make(*bodies, cycle_ms: int = 1, trace=None, hscs=(), startup=None, time_error=None, **config):
        io = MemoryIO(hscs=hscs)
        clock = VirtualClock(cycle_ms * 1_000_000)
        program = Program([Body(i + 1, b) for i, b in enumerate(bodies)], startup=startup,
                          time_error=time_error)
        cpu = CPU(program, tags, io, clock, CPUConfig(**config), trace=trace)
        return SimpleNamespace(cpu=cpu, io=io, clock=clock)

    return make
