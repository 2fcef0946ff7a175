"""The program library on the server: checks, versions over a restart, roles, and no change under the drum.

Against the real tag table on a toy bench (`panel_bench`), over HTTP with real sessions;
the step table the PLC ends up holding is compared with what the shipped program file says.
"""
from __future__ import annotations

import asyncio

import pytest
from hypothesis import given, settings, strategies as st

from hmi.hmi_config import DEFAULT_PATH, load_hmi_config
from hmi.programs import ProgramLibrary, ProgramRefused, check_program
from hmi.run_state import RunState, bench_state
from hmi.server import HmiServer
from hmi.users import UserStore
from networks.program_file import PRESET_SPEEDS_KMH, load_program, preset_number
from tests.hmi.conftest import ENGINEER, OPERATOR, VIEWER, login, origin, serve
from tests.hmi.panel_bench import panel_link

GOOD = {"name": "Rear shock, customer B", "steps": [{"speed_kmh": 18, "rotations": 300}, {"speed_kmh": 35, "rotations": 200}],
        "cycles": 2}


def fields(exc: ProgramRefused) -> list[str]:
    return [e["field"] for e in exc.errors]


def test_every_bad_field_is_named_in_both_languages():
    with pytest.raises(ProgramRefused) as err:
        check_program({"name": " ", "steps": [{"speed_kmh": 13, "rotations": 0}, {"speed_kmh": 12, "rotations": 2.5}],
                       "cycles": 0, "count_limit": 10**9})
    assert fields(err.value) == ["name", "steps.1.speed_kmh", "steps.1.rotations", "steps.2.rotations", "cycles", "count_limit"]
    by_field = {e["field"]: e for e in err.value.errors}
    assert by_field["steps.1.speed_kmh"]["sv"].startswith("Steg 1, hastighet")
    assert by_field["steps.2.rotations"]["en"].startswith("Step 2, rotations")
    with pytest.raises(ProgramRefused) as err:
        check_program({"name": "x", "steps": [GOOD["steps"][0]] * 17})
    assert fields(err.value) == ["steps"]
    with pytest.raises(ProgramRefused) as err:
        check_program({"name": "x", "steps": [{"speed_kmh": 12, "rotations": 10_000_000}] * 11})   # total above Count_Limit's max
    assert fields(err.value) == ["count_limit"]


@settings(max_examples=60, deadline=None)
@given(steps=st.lists(st.fixed_dictionaries({"speed_kmh": st.sampled_from([*PRESET_SPEEDS_KMH, 0.0, 13.0, 50.0]),
                                             "rotations": st.integers(-5, 10_000_005)}), min_size=0, max_size=18),
       cycles=st.integers(-1, 100_001))
def test_a_program_is_saved_exactly_when_every_field_is_within_its_limits(steps, cycles):
    data = {"name": "P", "steps": steps, "cycles": cycles}
    valid = (1 <= len(steps) <= 16 and all(s["speed_kmh"] in PRESET_SPEEDS_KMH and 1 <= s["rotations"] <= 10_000_000 for s in steps)
             and 1 <= cycles <= 100_000 and cycles * sum(s["rotations"] for s in steps) <= 100_000_000)
    try:
        program = check_program(data)
    except ProgramRefused as exc:
        assert not valid and exc.errors
        return
    assert valid and [preset_number(s.speed_kmh) for s in program.steps] == [preset_number(s["speed_kmh"]) for s in steps]


def test_saved_programs_keep_their_versions_over_a_restart(tmp_path):
    clock = iter(range(1_000, 10_000, 1_000))
    lib = ProgramLibrary(tmp_path, lambda: next(clock))
    first = lib.save(GOOD, "erik")
    second = lib.save(GOOD | {"cycles": 3}, "anna", first.id)
    assert (first.id, first.version, second.version) == ("lab:rear-shock-customer-b", 1, 2)
    again = ProgramLibrary(tmp_path, lambda: 0)                          # a restart
    assert [(e.version, e.saved_by, e.saved_ns, e.program.cycles) for e in again.history(first.id)] == \
        [(1, "erik", 1000, 2), (2, "anna", 2000, 3)]
    assert again.get(first.id).program.count_limit == 3 * 500
    ids = [e.id for e in again.entries()]
    assert ids[:4] == ["shipped:bench_10k", "shipped:cyclic_multispeed", "shipped:demo", "shipped:front_fork"]
    assert ids[4:] == [first.id]
    with pytest.raises(ProgramRefused) as err:                              # a shipped program is never overwritten
        again.save(load_program("demo").model_dump(), "erik", "shipped:demo")
    assert fields(err.value) == ["name"] and "Demonstration, seven speeds" in err.value.errors[0]["sv"]
    with pytest.raises(ProgramRefused):                                     # nor renamed onto another's name
        again.save(GOOD | {"name": "Front fork, customer"}, "erik", first.id)


@pytest.fixture
def bench_hmi(users_file, tmp_path):
    link = panel_link()
    config = load_hmi_config(DEFAULT_PATH, {t.name for t in link.tags})
    return HmiServer(link, UserStore.load(users_file), config, tmp_path / "state")


async def post(client, csrf, route, body):
    r = await client.post(route, json=body, headers={"Origin": origin(client), "X-CSRF-Token": csrf})
    return r.status, await r.json()


async def wait_for(predicate, timeout_s=3.0):
    for _ in range(int(timeout_s / 0.02)):
        if predicate():
            return True
        await asyncio.sleep(0.02)
    return False


def test_operator_chooses_engineer_edits_viewer_watches(bench_hmi):
    async def go():
        async with serve(bench_hmi) as c:
            csrf = await login(c, VIEWER)
            status, r = await post(c, csrf, "/api/programs/choose", {"id": "shipped:front_fork"})
            assert status == 403 and r["say"]["sv"] == "lisa är betraktare och kan inte ändra något"
            c.session.cookie_jar.clear()
            csrf = await login(c, OPERATOR)
            status, r = await post(c, csrf, "/api/programs/save", {"program": GOOD})
            assert status == 403 and r["say"]["sv"] == "Bara en ingenjör kan ändra program"
            status, r = await post(c, csrf, "/api/write", {"tag": "Count_Limit", "value": 99})
            assert status == 409 and "library" in r["message"]          # the count limit belongs to the program
            status, r = await post(c, csrf, "/api/programs/choose", {"id": "shipped:front_fork"})
            assert (status, r["outcome"], r["say"]["sv"]) == (200, "loaded", "Laddat: Front fork, customer")
            assert await wait_for(lambda: bench_hmi.link.read_all()["Steps_In_Program"] == 1)
            values = bench_hmi.link.read_all()
            assert (values["Step1_Preset"], values["Step1_Rotations"], values["Step2_Preset"], values["Count_Limit"]) == \
                (preset_number(25), 20000, 0, 20000)
            c.session.cookie_jar.clear()
            csrf = await login(c, ENGINEER)
            status, r = await post(c, csrf, "/api/programs/save", {"program": GOOD | {"steps": [{"speed_kmh": 19, "rotations": 5}]}})
            assert status == 422 and [e["field"] for e in r["errors"]] == ["steps.1.speed_kmh"]
            assert r["say"]["sv"].startswith("Steg 1, hastighet: en av förvalen")
            status, r = await post(c, csrf, "/api/programs/save", {"program": GOOD})
            assert (status, r["id"], r["version"]) == (200, "lab:rear-shock-customer-b", 1)
            info = await (await c.get("/api/programs")).json()
            lab = [p for p in info["programs"] if p["id"] == r["id"]][0]
            assert (lab["saved_by"], lab["version"], info["loaded"]) == ("erik", 1, "shipped:front_fork")
    asyncio.run(go())
    saved = [a for a in bench_hmi.audit.read() if "saved" in a]
    assert [(a["user"], a["saved"], a["version"]) for a in saved] == [("erik", "lab:rear-shock-customer-b", 1)]


def test_a_program_chosen_while_the_drum_turns_waits_for_the_stop(bench_hmi):
    link = bench_hmi.link
    link.values |= {"Drive_Bus_Standby": True, "Program_Mode": True}

    async def go():
        async with serve(bench_hmi) as c:
            csrf = await login(c, OPERATOR)
            status, r = await post(c, csrf, "/api/press", {"tag": "Start_Button"})
            assert r["outcome"] == "done"
            assert await wait_for(lambda: bench_hmi.derived.get("Bench_State") == "running")
            status, r = await post(c, csrf, "/api/programs/choose", {"id": "shipped:front_fork"})
            assert (status, r["outcome"]) == (202, "pending") and r["say"]["sv"].startswith("Väntar på stopp")
            await asyncio.sleep(0.3)
            assert link.read_all()["Steps_In_Program"] == 7 and bench_hmi.pending is not None   # the drum still turns
            await post(c, csrf, "/api/press", {"tag": "Stop_Button"})
            assert await wait_for(lambda: link.read_all()["Steps_In_Program"] == 1)
            assert bench_hmi.pending is None and bench_hmi.loaded_id == "shipped:front_fork"
    asyncio.run(go())


def test_the_run_state_comes_from_the_drive_not_from_the_last_command():
    still = {"Drive_Output_Hz": 0.0, "Drive_Command": 0, "Program_Active": False, "Drive_Bus_Standby": True}
    assert bench_state(still) == "stopped"
    assert bench_state(still | {"Drive_Command": 0x101, "Drive_Output_Hz": 20.0}) == "running"
    assert bench_state(still | {"Drive_Output_Hz": 12.0}) == "stopping"           # run bit gone, still ramping down
    assert bench_state(still | {"Program_Active": True}) == "stopped"              # the program believes, the drive does not
    assert bench_state(still | {"Start_Refused": True, "Stop_TC_Fault": False, "Comm_Fault": False}) == "stopped"
    assert bench_state(still | {"Drive_Output_Hz": 20.0, "Drive_Command": 0x101, "Comm_Fault": True}) == "fault"
    # a refused start stands while its cause does, and clears itself once the cause is gone
    refused = still | {"Start_Refused": True, "Drive_Bus_Standby": False}
    assert bench_state(refused) == "refused"
    assert bench_state(refused | {"Drive_Bus_Standby": True}) == "stopped"


def test_a_temperature_stop_keeps_the_thermometer_that_tripped():
    rs = RunState()
    v = {f"TC{n}_{k}": x for n in range(1, 5) for k, x in (("C", 30.0), ("Lower", 10.0), ("Upper", 80.0), ("Active", True))}
    v |= {"TC2_C": 83.5, "TC3_C": 81.0, "TC4_Active": False, "TC4_C": 99.0}
    assert rs.derive(v)["Temp_Trip"] is None
    trip = rs.derive(v | {"Stop_Temperature": True})["Temp_Trip"]
    assert trip == {"tc": 2, "value": 83.5, "limit": 80.0, "side": "upper"}          # the worst active one
    assert rs.derive(v | {"Stop_Temperature": True, "TC2_C": 70.0})["Temp_Trip"] == trip   # kept while the stop stands
    assert rs.derive(v)["Temp_Trip"] is None
