"""An FMI 3.0 co-simulation FMU behind the bench: built here with PythonFMU3 (a first-order
follower of the road height, nothing of ours in it), run through FMPy's FMI 3.0 calls."""
from __future__ import annotations

import pytest

pytest.importorskip("fmpy", reason="FMPy (the test extra) runs the FMUs")
pythonfmu3 = pytest.importorskip("pythonfmu3", reason="PythonFMU3 (the test extra) builds the FMI 3.0 FMU")

from drive_sim.plant.fmu_plant import FmuMap, FmuPlant, check_fmu  # noqa: E402
from job.harness import Harness  # noqa: E402
from plc.snapshot import SnapshotError  # noqa: E402

FOLLOWER = '''
from pythonfmu3 import Fmi3Causality, Fmi3Slave, Float64


class Follower(Fmi3Slave):
    """travel' = (road_height - travel) / 20 ms"""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.time = 0.0
        self.road_height = 0.0
        self.travel = 0.0
        self.register_variable(Float64("time", causality=Fmi3Causality.independent))
        self.register_variable(Float64("road_height", causality=Fmi3Causality.input, start=0.0))
        self.register_variable(Float64("travel", causality=Fmi3Causality.output))

    def do_step(self, current_time, step_size):
        self.travel += (self.road_height - self.travel) * min(1.0, step_size / 0.02)
        return True
'''
MAP = FmuMap.model_validate({"inputs": {"road_height": "road_height"}, "outputs": {"travel": "travel"}})


@pytest.fixture(scope="module")
def fmu3(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fmi3")
    script = folder / "follower.py"
    script.write_text(FOLLOWER)
    return pythonfmu3.FmuBuilder.build_FMU(script, dest=folder)


def test_an_fmi3_fmu_follows_the_cams_behind_the_bench(fmu3):
    md, found = check_fmu(fmu3, MAP)
    assert md.fmiVersion == "3.0" and set(found) == {"road_height", "travel"}
    h = Harness.build("demo", plant=FmuPlant(fmu3, MAP), trace=False)
    travel: list[float] = []
    h.run_until(lambda b: b.read("Rotations_Since_Reset") >= 2,
                on_cycle_end=lambda b: travel.append(b.session.plant.travel_m or 0.0), max_cycles=3000)
    assert h.read("Rotations_Since_Reset") >= 2
    # The default run's cams are 50 and 30 mm high: the follower rises over each and settles back.
    assert 0.02 < max(travel) <= 0.05 and min(travel[-20:]) < 0.01
    h.session.close()


def test_an_fmu_that_cannot_save_its_state_is_refused_by_name(fmu3):
    h = Harness.build("demo", plant=FmuPlant(fmu3, MAP), trace=False)
    h.step(3)
    if h.session.plant.md.coSimulation.canGetAndSetFMUstate:
        pytest.skip("this PythonFMU3 declares it can save its state")
    with pytest.raises(SnapshotError, match=r"Follower.fmu: the FMU cannot save its state"):
        h.snapshot()
    h.session.close()
