"""Alarms come, go and are acknowledged (who, when), and their history survives a restart of the HMI."""
from __future__ import annotations

import asyncio
import json

from hmi.plc_link import MemoryLink
import pytest

from tests.hmi.conftest import OPERATOR, VIEWER, login, origin, serve


def test_alarm_come_acknowledge_go_and_history_after_restart(make_hmi, tmp_path):
    state = tmp_path / "state"
    hmi = make_hmi(state=state)
    hmi.sample()
    assert hmi.alarms.standing() == []
    hmi.link.set("Comm_Fault", True)
    hmi.link.set("Temp_1", 95.0)
    hmi.link.set("Count_Limit_Reached", True)
    events = [m for m in hmi.sample() if m["type"] == "alarms"][0]["events"]
    assert {(e["alarm"], e["event"]) for e in events} == {("comm_fault", "came"), ("overheat", "came"),
                                                         ("count_limit", "came")}
    standing = hmi.alarms.standing()
    assert [(a["alarm"], a["alarm_class"]) for a in standing] == [
        ("comm_fault", "fault"), ("overheat", "warning"), ("count_limit", "info")]   # faults first
    assert [a["unacknowledged"] for a in standing] == [True, True, False]           # info needs none
    hmi.link.set("Temp_1", 40.0)
    hmi.sample()
    gone = {a["alarm"]: a for a in hmi.alarms.standing()}["overheat"]
    assert not gone["active"] and gone["went_ns"] and gone["unacknowledged"]   # gone, still shown until acknowledged
    acked = hmi.alarms.acknowledge("overheat", "olle")
    assert [(r["alarm"], r["user"]) for r in acked] == [("overheat", "olle")]
    assert "overheat" not in {a["alarm"] for a in hmi.alarms.standing()}
    assert hmi.alarms.acknowledge("overheat", "olle") == []                  # nothing left to acknowledge
    with pytest.raises(KeyError):
        hmi.alarms.acknowledge("no_such_alarm", "olle")

    again = make_hmi(state=state)   # a restart: a new server on the same state folder
    assert again.alarms.active() == ["comm_fault", "count_limit"]
    assert [(e["alarm"], e["event"]) for e in again.alarms.history()] == [
        ("comm_fault", "came"), ("count_limit", "came"), ("overheat", "came"), ("overheat", "went"),
        ("overheat", "acknowledged")]
    comm = again.alarms.standing()[0]
    assert comm["alarm"] == "comm_fault" and comm["unacknowledged"] and comm["text_en"] == "Communication fault"
    again.alarms.acknowledge("all", "lisa")
    third = make_hmi(state=state)
    assert third.alarms.standing()[0]["acked_by"] == "lisa"
    # both cleared while the HMI was down: the first sample records it, and, acknowledged or
    # needing no acknowledgement, they leave the banner
    third.sample()
    assert third.alarms.standing() == [] and third.alarms.history()[-1]["event"] == "went"


def test_history_written_before_acknowledgements_is_still_read(make_hmi, tmp_path):
    state = tmp_path / "state"
    state.mkdir()
    (state / "alarms.jsonl").write_text('{"t_ns": 1, "alarm": "comm_fault", "text": "x", "state": "raised"}\n'
                                        '{"t_ns": 2, "alarm": "comm_fault", "text": "x", "state": "cleared"}\n'
                                        '{"t_ns": 3, "alarm": "drive_fault", "text": "y", "state": "raised"}\n')
    hmi = make_hmi(state=state)
    assert hmi.alarms.active() == ["drive_fault"]
    assert [e["event"] for e in hmi.alarms.history()] == ["came", "went", "came"]


def test_acknowledge_over_http_needs_an_operator_and_is_audited(make_hmi):
    hmi = make_hmi()

    async def go():
        async with serve(hmi) as c:
            hmi.link.set("Drive_Fault", True)
            await asyncio.sleep(0.3)
            assert hmi.alarms.standing()[0]["unacknowledged"]
            csrf = await login(c, VIEWER)
            r = await c.post("/api/ack", json={"alarm": "all"}, headers={"Origin": origin(c), "X-CSRF-Token": csrf})
            assert r.status == 403
            csrf = await login(c, OPERATOR)
            r = await c.post("/api/ack", json={"alarm": "drive_fault"},
                             headers={"Origin": origin(c), "X-CSRF-Token": csrf})
            assert r.status == 200 and (await r.json())["acknowledged"] == 1
            a = hmi.alarms.standing()[0]
            assert a["acked_by"] == "olle" and a["acked_ns"] and a["active"]
    asyncio.run(go())
    audit = hmi.audit.read()
    assert [(a["result"], a.get("acknowledged")) for a in audit] == [("refused", None), ("written", ["drive_fault"])]


def test_values_trends_and_alarms_are_pushed_to_a_viewer(make_hmi, tags):
    link = MemoryLink(list(tags))
    hmi = make_hmi(link=link)

    async def go():
        async with serve(hmi) as c:
            await login(c, VIEWER)
            ws = await c.ws_connect("/ws", headers={"Origin": origin(c)})
            hello = json.loads((await ws.receive(timeout=5)).data)
            assert hello["type"] == "hello" and hello["can_write"] is False
            assert hello["trends"]["tags"] == ["Speed_Kmh", "Temp_1", "Temp_2", "Temp_3", "Temp_4"]
            link.set("Speed_Kmh", 25.0)
            link.set("Drive_Fault", True)
            seen = {}
            for _ in range(30):
                m = json.loads((await ws.receive(timeout=2)).data)
                seen.setdefault(m["type"], []).append(m)
                if "values" in seen and "alarms" in seen and len(seen.get("trend", [])) >= 2:
                    break
            assert any(v["values"].get("Speed_Kmh") == 25.0 for v in seen["values"])
            assert [a["alarm"] for a in seen["alarms"][0]["standing"]] == ["drive_fault"]
            assert seen["trend"][-1]["values"]["Speed_Kmh"] == 25.0
            # unchanged values are not sent again
            later = [json.loads((await ws.receive(timeout=2)).data) for _ in range(3)]
            assert all(m["type"] == "trend" for m in later)
            await ws.close()
    asyncio.run(go())


def test_push_rate_is_at_most_ten_per_second(make_hmi, tags):
    """The pages get at most 10 pushes a second, however fast the PLC changes."""
    link = MemoryLink(list(tags), logic=lambda v: v.__setitem__("Speed_Kmh", v["Speed_Kmh"] + 1.0), cycle_s=0.001)
    hmi = make_hmi(link=link)

    async def go():
        async with serve(hmi) as c:
            await login(c, VIEWER)
            ws = await c.ws_connect("/ws", headers={"Origin": origin(c)})
            await ws.receive(timeout=5)
            loop = asyncio.get_running_loop()
            t0, n = loop.time(), 0
            while loop.time() - t0 < 1.0:
                m = json.loads((await ws.receive(timeout=2)).data)
                n += m["type"] == "values"
            await ws.close()
            return n, loop.time() - t0
    n, elapsed = asyncio.run(go())
    assert 1 <= n <= 10 * elapsed + 1
