"""Shared fixtures of the program tests: a scan context for instruction tests, and quick sessions."""
from __future__ import annotations

import pytest
from hypothesis import Phase, settings

from job.session import Timing, build_session
from networks.program_file import TestProgram
from plc.tags import TagTable
from networks.program import tags_path

# Mutation testing (`mutmut run`, docs/program.md) passes --hypothesis-profile=mutmut: a failing example
# is enough to kill a mutant, so it is not shrunk (shrinking can take minutes per mutant).
settings.register_profile("mutmut", phases=[Phase.explicit, Phase.reuse, Phase.generate], database=None)


class FakeScan:
    """The part of the scan context the Modbus instructions use: addresses, time, externals."""

    def __init__(self) -> None:
        self.mem: dict[str, int] = {}
        self.now_ns = 0
        self.externals: list = []

    def __getitem__(self, key: str) -> int:
        return self.mem.get(key, 0)

    def __setitem__(self, key: str, value) -> None:
        self.mem[key] = value

    def external(self, key, poll):
        result = poll()
        if result is not None:
            self.externals.append((key, result))
        return result


@pytest.fixture
def scan() -> FakeScan:
    return FakeScan()


@pytest.fixture(scope="session")
def tags() -> TagTable:
    return TagTable.load(tags_path())


def program(*steps: tuple[float, int], cycles: int = 1, count_limit: int | None = None) -> TestProgram:
    return TestProgram(name="test", steps=[{"speed_kmh": v, "rotations": n} for v, n in steps],
                       cycles=cycles, count_limit=count_limit)


def session(tags: TagTable, prog: TestProgram | str = "demo", actions=(), **kw):
    """A virtual-time session on the stand-in at a 20 ms cycle, with no default actions (the test
    scripts them), quiet, untraced; `kw` are `build_session`'s."""
    kw.setdefault("plant", "standin")
    kw.setdefault("timing", Timing(cycle_ms=20.0))
    return build_session(prog, actions=list(actions), tags=tags, **kw)


def press(sess, tag: str, hold_s: float = 0.1) -> None:
    """Press and release an HMI button, scanning while it is held."""
    sess.cpu.queue_write(tag, True)
    sess.run_for(hold_s)
    sess.cpu.queue_write(tag, False)
    sess.step()


def start_program(sess) -> None:
    """Initialise, choose program control, start: the technician's usual sequence."""
    sess.start()
    press(sess, "Init_Button")
    sess.run_for(0.3)
    press(sess, "Program_Button")
    press(sess, "Start_Button")


@pytest.fixture(scope="session")
def h():
    """The helpers above, for test modules (conftest is not importable under --import-mode=importlib)."""
    from types import SimpleNamespace

    return SimpleNamespace(program=program, session=session, press=press, start_program=start_program)
