"""The program's behaviour against its recorded reference traces (`reference_traces.py`).

Every shipped program on both plants and eight seeded random action scripts were recorded
before the layers were reorganised; the same runs must give the same trace, record for
record, and the same summary. Where behaviour is changed on purpose, the cases are recorded
again in that commit (`python tests/program/reference_traces.py record tests/program/reference`).
"""
from __future__ import annotations

import importlib.util
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

HERE = Path(__file__).parent
_spec = importlib.util.spec_from_file_location("reference_traces", HERE / "reference_traces.py")
ref = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ref)
FOLDER = HERE / "reference"

pytestmark = pytest.mark.subprocess


@pytest.fixture(scope="module")
def fingerprints(tmp_path_factory):
    """Every case, two `camdrum run`s at a time (each is one process on one core): name -> future."""
    with ThreadPoolExecutor(max_workers=2) as pool:
        futures = {name: pool.submit(ref.fingerprint, args, tmp_path_factory.mktemp(name))
                   for name, args in sorted(ref.cases().items())}   # in the order the tests wait for them
        yield futures
        for future in futures.values():
            future.cancel()


@pytest.mark.parametrize("name", sorted(ref.cases()))
def test_the_run_gives_its_recorded_trace(name, fingerprints):
    difference = ref.first_difference(ref.load(FOLDER, name), fingerprints[name].result(timeout=600))
    assert difference is None, difference


def test_a_changed_run_is_told_apart(tmp_path):
    """The comparison can fail: the demo at a 20 ms cycle is not the recorded 10 ms one, and it says where."""
    got = ref.fingerprint(["demo", "--plant", "standin", "--cycle-ms", "20"], tmp_path)
    diff = ref.first_difference(ref.load(FOLDER, "demo-standin"), got)
    assert diff is not None and diff.startswith("trace record")


def test_every_shipped_program_is_a_case():
    from networks.program_file import shipped_programs

    assert {name for name, _, _ in ref.PROGRAM_CASES} == set(shipped_programs())
