"""The program's shape: the thesis's 29 networks and the inferred 30th, the inferred ones marked, the tag table, the test programs."""
from __future__ import annotations

import importlib

import pytest

from networks.drive_map import DriveMap
from networks.program import build_program
from networks.program_file import ProgramFileError, load_program, parse_program, shipped_programs
from rig.profile import load_profile
from plc.modbus import Port

SCREENS = {"root", "program", "temperature", "cooling", "velocity"}


@pytest.fixture(scope="module")
def built():
    return build_program(DriveMap.from_profile(load_profile("nfo-sinus")), Port(), load_program("demo"))


def test_networks_1_to_30_in_order(built):
    assert [n.number for n in built.networks] == list(range(1, 31))
    assert all(n.title for n in built.networks)


@pytest.mark.parametrize("number", [15, 20, 27, 30])
def test_inferred_networks_say_so(built, number):
    net = built.networks[number - 1]
    doc = importlib.import_module(type(net).__module__).__doc__
    assert "INFERRED" in doc and "inferred" in net.title


def test_tag_table_covers_the_five_screens_with_units_and_limits(tags):
    screens = set()
    for t in tags:
        screens |= {t.screen} if isinstance(t.screen, str) else set(t.screen or ())
    assert SCREENS <= screens
    assert tags["HSC1_Count"].address == "%ID1000"
    assert [tags[f"TC{n}_Raw"].address for n in range(1, 5)] == ["%IW96", "%IW98", "%IW100", "%IW102"]
    assert [tags[x].address for x in ("Air_Valve", "Fan_Outlet", "Motor_Casing_Fan")] == ["%Q0.0", "%Q0.1", "%Q0.2"]
    for t in tags:
        if t.access == "read-write" and t.type == "Real":
            assert t.min is not None and t.max is not None and t.unit, t.name
    assert all(t.description for t in tags)


def test_every_tag_the_networks_touch_is_in_the_table(h, tags):
    """A traced demo run records each network's reads and writes: all are table tags or % addresses."""
    s = h.session(tags, "demo")
    h.start_program(s)
    s.run_for(3)
    assert s.cpu.mode == "RUN"  # an unknown tag would have raised and put the CPU in STOP


def test_shipped_programs_validate():
    assert {"demo", "front_fork", "cyclic_multispeed"} <= set(shipped_programs())
    demo = load_program("demo")
    assert sorted({s.speed_kmh for s in demo.steps}) == [12, 18, 20, 25, 35, 40, 45]
    cyc = load_program("cyclic_multispeed")
    assert cyc.count_limit == cyc.cycles * sum(s.rotations for s in cyc.steps)


@pytest.mark.parametrize("text,where", [
    ("name: x\nsteps:\n  - {speed_kmh: 13, rotations: 3}\n", ":3: field steps.0.speed_kmh"),
    ("name: x\nsteps:\n  - {speed_kmh: 12, rotations: 0}\n", ":3: field steps.0.rotations"),
    ("name: x\nsteps: []\n", ":2: field steps"),
    ("name: x\nsteps:\n  - {speed_kmh: 12, rotations: 3}\nspeed: 4\n", ":4: field speed"),
    ("name: [\n", ":2: not valid YAML"),
])
def test_bad_program_files_name_file_line_and_field(text, where):
    with pytest.raises(ProgramFileError) as e:
        parse_program(text, "p.yaml")
    assert str(e.value).startswith("p.yaml:") and where in str(e.value)


def test_every_network_is_ladder_rungs_drawn_with_its_tags_names_and_addresses(built, tags):
    """Issue 15: all 29 run from their declaration and draw from it; the SCL-like boxes are calculations with
    a docstring, and few: the profile's decode and encode of register words and the preset acknowledgement."""
    from html import escape

    from plc.ladder import Calc, LadderNetwork
    from plc.ladder.elements import operand_kind, walk
    from plc.ladder.svg import render_network

    calcs = set()
    for net in built.networks:
        assert isinstance(net, LadderNetwork), net.number
        svg = render_network(net, tags)
        for rung in net.rungs:
            for el in walk(rung):
                if isinstance(el, Calc):
                    assert el.fn.__doc__, (net.number, el.name)
                    calcs.add(el.fn.__qualname__.split(".")[0])
                for op in el.operands():
                    if operand_kind(op) == "tag":
                        assert escape(f'"{op}"') in svg and tags[op].address in svg, (net.number, op)
    assert calcs <= {"decoder", "encoder", "at_resolution"}, calcs
