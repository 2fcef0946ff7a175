"""Alarms follow their conditions, and their history survives a restart of the HMI."""
from __future__ import annotations

import asyncio
import json

from hmi.plc_link import MemoryLink
from tests.hmi.conftest import VIEWER, login, origin, serve


def test_alarm_raise_clear_and_history_after_restart(make_hmi, tags, tmp_path):
    state = tmp_path / "state"
    hmi = make_hmi(state=state)
    hmi.sample()
    assert hmi.alarms.active() == []
    hmi.link.set("Comm_Fault", True)
    hmi.link.set("Temp_1", 95.0)
    out = hmi.sample()
    alarms = [m for m in out if m["type"] == "alarms"][0]
    assert {e["alarm"] for e in alarms["events"]} == {"comm_fault", "overheat"}
    assert set(hmi.alarms.active()) == {"comm_fault", "overheat"}
    hmi.link.set("Temp_1", 40.0)
    hmi.sample()
    assert hmi.alarms.active() == ["comm_fault"]

    again = make_hmi(state=state)   # a restart: a new server on the same state folder
    assert again.alarms.active() == ["comm_fault"]
    assert [(e["alarm"], e["state"]) for e in again.alarms.history()] == [
        ("comm_fault", "raised"), ("overheat", "raised"), ("overheat", "cleared")]
    # the fault cleared while the HMI was down: the first sample records it
    again.sample()
    assert again.alarms.active() == [] and again.alarms.history()[-1]["state"] == "cleared"


def test_values_trends_and_alarms_are_pushed_to_a_viewer(make_hmi, tags):
    link = MemoryLink(list(tags))
    hmi = make_hmi(link=link)

    async def go():
        async with serve(hmi) as c:
            await login(c, VIEWER)
            ws = await c.ws_connect("/ws", headers={"Origin": origin(c)})
            hello = json.loads((await ws.receive()).data)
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
            assert seen["alarms"][0]["active"] == ["drive_fault"]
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
            await ws.receive()
            loop = asyncio.get_running_loop()
            t0, n = loop.time(), 0
            while loop.time() - t0 < 1.0:
                m = json.loads((await ws.receive(timeout=2)).data)
                n += m["type"] == "values"
            await ws.close()
            return n, loop.time() - t0
    n, elapsed = asyncio.run(go())
    assert 1 <= n <= 10 * elapsed + 1
