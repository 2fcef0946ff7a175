"""awlsim as an independent S7 oracle (issue 15): the instruction library and networks on random inputs.

Every difference must be one of those listed, with its reason, in docs/runtime.md.
Skipped where awlsim is not installed (`pip install '.[peers]'`).
"""
from __future__ import annotations

import pytest
from hypothesis import given, settings, strategies as st

pytest.importorskip("awlsim", reason="awlsim is an optional peer: pip install '.[peers]'")

from plc.ladder.peers.awlsim_oracle import INPUTS, InstructionOracle, NetworkOracle  # noqa: E402
from plc.tags import TagTable  # noqa: E402

steps = st.lists(st.tuples(st.integers(1, 40), st.lists(st.booleans(), min_size=len(INPUTS), max_size=len(INPUTS))),
                 min_size=10, max_size=120)


@settings(max_examples=60, deadline=None)
@given(pts=st.tuples(st.integers(1, 120), st.integers(1, 120), st.integers(1, 120)), pv=st.integers(0, 4),
       seq=steps)
def test_instructions_agree_with_awlsim_but_for_the_listed_tp_differences(pts, pv, seq):
    o = InstructionOracle(pts, pv)
    for dt, bits in seq:
        o.step(dt, dict(zip(INPUTS, bits)))
    assert [d for d in o.differences if not d.output.startswith("TP.")] == []
    # Each stretch of TP differences starts at a scan with one of the two known reasons.
    steps_differing = sorted({d.step for d in o.differences})
    for i, step in enumerate(steps_differing):
        if i == 0 or steps_differing[i - 1] != step - 1:
            assert o.reasons[step] is not None, (step, [d for d in o.differences if d.step == step])


def test_the_tp_edge_at_the_pulse_end_is_where_awlsim_and_we_part():
    """IN falls during the pulse and rises exactly PT after the pulse began: we start a new pulse."""
    o = InstructionOracle((50, 50, 50), 1)
    x = dict.fromkeys(INPUTS, False)
    for dt, tp_in in ((10, True), (10, False), (10, False), (10, False), (10, False), (10, True), (10, True)):
        o.step(dt, {**x, "TP.IN": tp_in})
    tp = [d for d in o.differences if d.output == "TP.Q"]
    assert tp and tp[0].step == 5 and tp[0].ours is True and tp[0].awlsim is False
    assert o.reasons[5].startswith("a rising edge of IN in the very scan the pulse ends")


@pytest.fixture(scope="module")
def tags():
    from networks.program import tags_path

    return TagTable.load(tags_path())


N21_AWL = """
	L {Rotations_Since_Reset}
	L {Count_Limit}
	>=D
	= {Count_Limit_Reached}
	= M 900.0
	U {Stop_Count_Limit}
	= M 900.1
	U M 900.0
	U(
	O {Program_Active}
	O M 900.1
	)
	= M 900.2
	U M 900.2
	UN M 900.1
	S {Program_Completed}
	U M 900.2
	= {Stop_Count_Limit}
"""
N27_AWL = "\tCLR\n\t= M 900.3\n" + "".join(f"""
	L {{TC{n}_Raw}}
	L -2700
	<I
	= M 900.0
	L {{TC{n}_Raw}}
	L 13720
	>I
	O M 900.0
	= {{TC{n}_Fault}}
	U {{TC{n}_Fault}}
	UN M 900.3
	U {{TC{n}_Active}}
	S M 900.3
""" for n in range(1, 5)) + "\tU M 900.3\n\t= {Stop_TC_Fault}\n"
N29_AWL = """
	U(
	O {Air_Run}
	O {Test_Air}
	)
	= {Air_Valve}
	U(
	O {Fan_Run}
	O {Test_Fan}
	)
	= {Fan_Outlet}
	U {Motor_Fan}
	= {Motor_Casing_Fan}
"""


def _n21():
    from networks.n21_count_limit import CountLimit
    return CountLimit(), N21_AWL, {"Rotations_Since_Reset": st.integers(0, 20), "Count_Limit": st.integers(5, 15),
                                   "Program_Active": st.booleans()}, \
        ["Count_Limit_Reached", "Stop_Count_Limit", "Program_Completed"]


def _n27():
    from networks.n27_thermocouple_faults import ThermocoupleFaults
    raw = st.one_of(st.integers(-32768, 32767), st.sampled_from([-2701, -2700, 13720, 13721, 32767]))
    return ThermocoupleFaults(), N27_AWL, {**{f"TC{n}_Raw": raw for n in range(1, 5)},
                                           **{f"TC{n}_Active": st.booleans() for n in range(1, 5)}}, \
        [*(f"TC{n}_Fault" for n in range(1, 5)), "Stop_TC_Fault"]


def _n29():
    from networks.n29_cooling_relays import CoolingRelays
    return CoolingRelays(), N29_AWL, {t: st.booleans() for t in ("Air_Run", "Test_Air", "Fan_Run", "Test_Fan",
                                                                 "Motor_Fan")}, \
        ["Air_Valve", "Fan_Outlet", "Motor_Casing_Fan"]


@pytest.mark.parametrize("which", [_n21, _n27, _n29], ids=["n21", "n27", "n29"])
@settings(max_examples=15, deadline=None)
@given(data=st.data())
def test_networks_agree_with_their_awl_translation(tags, which, data):
    net, awl, inputs, outputs = which()
    o = NetworkOracle(net, awl, tags, list(inputs), outputs)
    for _ in range(data.draw(st.integers(5, 60))):
        o.step({name: data.draw(strategy) for name, strategy in inputs.items()})
    assert o.differences == []


def test_the_network_oracle_can_fail(tags):
    """A translation that compares with > instead of >= differs at the limit itself."""
    net, awl, inputs, outputs = _n21()
    o = NetworkOracle(net, awl.replace(">=D", ">D"), tags, list(inputs), outputs)
    o.step({"Rotations_Since_Reset": 10, "Count_Limit": 10, "Program_Active": True})
    assert {d.output for d in o.differences} >= {"Count_Limit_Reached"}
