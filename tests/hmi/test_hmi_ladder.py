"""The networks as LAD with program status: in the training replay, and read-only on the live HMI (issue 15)."""
from __future__ import annotations

import asyncio
import html

import pytest

from hmi.ladder_view import ReplayLadder, deciding
from hmi.replay import Replay
from job.session import Wiring, build_session
from networks.program import program_factory
from plc.ladder.elements import walk


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    """A demo run, traced, with the live box state of networks 2 and 22 after every scan."""
    path = tmp_path_factory.mktemp("lad") / "demo.jsonl"
    s = build_session("demo", plant="standin", trace=path)
    net2, net22 = s.cpu.program.networks[1], s.cpu.program.networks[21]
    live = {}
    while s.elapsed_s < 3:
        s.step()
        pulse = net22.instances["Pulse"]
        live[s.cpu.scan_count] = {"ET": pulse.ET, "Q": pulse.Q, "BUSY": net2.master.BUSY}
    s.close()
    s.cpu.close()
    replay = Replay.load(path)
    return replay, ReplayLadder(replay, program_factory()()), live


def test_the_replay_rebuilds_each_boxs_state_at_the_viewed_scan(demo_run):
    """Re-run on the recorded values, TP 'Pulse' (network 22) and Modbus_Master (network 2) show, at every
    sampled scan, what the live instances held at the end of that scan."""
    replay, lad, live = demo_run
    checked = 0
    for ri in range(replay.first_record + 1, replay.end_record, 5):
        rec = replay.record(ri)
        if rec["kind"] != "scan":
            continue
        where = {n["n"]: k for k, n in enumerate(rec["networks"])}
        net, status, _ = lad.status((ri, where[22]))
        tp = net.rungs[0].items[1]
        assert status.values[tp.id]["ET"] == live[rec["scan"]]["ET"], rec["scan"]
        assert status.flow[tp.id][1] == live[rec["scan"]]["Q"], rec["scan"]
        net, status, _ = lad.status((ri, where[2]))
        assert status.values[net.rungs[0].items[0].id]["BUSY"] == live[rec["scan"]]["BUSY"], rec["scan"]
        checked += 1
    assert checked > 50


def test_the_replays_coils_agree_with_what_the_trace_recorded(demo_run):
    replay, lad, _ = demo_run
    for ri in range(replay.first_record + 1, min(replay.end_record, 200), 3):
        rec = replay.record(ri)
        for k, entry in enumerate(rec["networks"]):
            net, status, _ = lad.status((ri, k))
            coils = [el for r in net.rungs for el in walk(r) if type(el).__name__ == "Coil" and not el.op.startswith("#")]
            for el in coils:
                if el.op in entry.get("w", {}):
                    last = [c for c in coils if c.op == el.op][-1]
                    assert status.flow[last.id][1] == entry["w"][el.op], (rec["scan"], entry["n"], el.op)


def test_why_draws_the_network_that_made_the_change_and_frames_the_contacts_that_decided_it(demo_run):
    replay, lad, _ = demo_run
    end = (replay.end_record - 1, 0)
    view = lad.view(end, why="Program_Active")
    assert view["network"] == 22 and view["why"]["new"] is True
    net = lad.networks[22]
    start_contact = net.rungs[0].items[0]                  # -| |- "Start_Button"
    assert start_contact.id in view["highlight"]
    assert 'fill="#ffe66a"' in view["svg"] and "Start_Button" in html.unescape(view["svg"])
    assert lad.view(end, why="TC1_Raw")["error"].startswith("TC1_Raw was not changed by a network")


def test_deciding_follows_locals_back_to_the_rung_that_read_the_change():
    from networks.n21_count_limit import CountLimit

    net = CountLimit()
    ids = deciding(net, "Stop_Count_Limit", {"Rotations_Since_Reset"})
    compare = net.rungs[0].items[0]                          # CMP Rotations_Since_Reset >= Count_Limit
    assert compare.id in ids and net.rungs[4].items[1].id in ids


def test_a_replay_of_a_program_without_ladder_networks_says_so(demo_run):
    from plc.program import Program

    replay, _, _ = demo_run
    assert "not declared as ladder" in ReplayLadder(replay, Program([])).view((replay.first_record + 1, 0))["error"]


def test_the_live_hmi_shows_a_chosen_network_read_only(make_hmi, tags):
    from aiohttp.test_utils import TestClient, TestServer

    from hmi.hmi_config import DEFAULT_PATH, load_hmi_config
    from hmi.plc_link import SessionLink
    from hmi.server import HmiServer, make_app
    from hmi.texts import Texts

    session = build_session("demo", plant="standin", wiring=Wiring.PACED, actions=[])
    link = SessionLink(session, list(session.cpu.tags))
    base = make_hmi()
    hmi = HmiServer(link, base.users, load_hmi_config(DEFAULT_PATH, {t.name for t in link.tags}),
                    base.state_dir, lab=True, texts=Texts(ui={}))

    async def go():
        client = TestClient(TestServer(make_app(hmi), host="127.0.0.1"))
        await client.start_server()
        try:
            assert (await client.get("/api/lad?n=22")).status == 401
            r = await client.get("/lad", allow_redirects=False)
            assert r.status == 302
            origin = str(client.make_url("/")).rstrip("/")
            r = await client.post("/login", json={"user": "lisa", "password": "viewer-pw-12"}, headers={"Origin": origin})
            assert r.status == 200
            scans = session.cpu.scan_count
            body = await (await client.get("/api/lad?n=22")).json()
            assert body["network"] == 22 and "<svg" in body["svg"] and body["scan"] >= scans
            assert [29, "Cooling relays"] in body["networks"]
            assert (await client.get("/api/lad?n=99")).status == 404
            assert (await client.get("/api/lad?n=x")).status == 400
            assert (await client.get("/lad")).status == 200
            assert (await client.post("/api/lad?n=22")).status == 405       # nothing here writes
        finally:
            await client.close()
    asyncio.run(go())


def test_camdrum_replay_refuses_an_unknown_profile_before_it_serves(demo_run, tmp_path, capsys):
    from hmi.replay_server import main

    trace = tmp_path / "t.jsonl"
    s = build_session("demo", plant="standin", trace=trace)
    s.run_for(0.2)
    s.close()
    s.cpu.close()
    assert main([str(trace), "--profile", "no-such-drive"]) == 2
    err = capsys.readouterr()
    assert "--profile no-such-drive: not a drive profile" in err.err and "http://" not in err.out
