"""The command lines: adding users, refusing bad files, and the trace playback link."""
from __future__ import annotations

import asyncio
import io
import sys

from hmi.hmi_config import DEFAULT_PATH as DEFAULT_HMI
from hmi.plc_link import ReadOnlyLink, TraceLink
from hmi.replay import Replay
from hmi.replay_server import main as replay_main
from hmi.server import main as hmi_main
from hmi.texts import DEFAULT_PATH as DEFAULT_TEXTS
from hmi.users import Role, UserStore
from tests.hmi.bench_trace import COUNT_LIMIT, record_bench_trace
from tests.hmi.conftest import HERE, VIEWER, login, origin, serve


def test_add_user_from_stdin(tmp_path, monkeypatch, capsys):
    users = tmp_path / "hmi_users.yaml"
    monkeypatch.setattr(sys, "stdin", io.StringIO("a-long-password\n"))
    assert hmi_main(["--config", str(users), "--add-user", "olle", "--role", "operator", "--password-stdin"]) == 0
    assert UserStore.load(users).verify("olle", "a-long-password") is Role.operator
    assert hmi_main(["--config", str(users), "--add-user", "olle"]) == 2
    assert "--role" in capsys.readouterr().err


def test_hmi_refuses_a_bad_users_file(tmp_path, capsys):
    users = tmp_path / "hmi_users.yaml"
    users.write_text("users:\n  olle: {role: boss, salt: x, scrypt: y}\n")
    assert hmi_main(["--config", str(users)]) == 2
    err = capsys.readouterr().err
    assert str(users) in err and ":2:" in err and "role" in err


def test_replay_refuses_a_file_that_is_not_a_trace(tmp_path, capsys):
    bad = tmp_path / "x.jsonl"
    bad.write_text('{"kind": "scan"}\n')
    assert replay_main([str(bad)]) == 2
    assert "header" in capsys.readouterr().err


def test_trace_link_plays_the_trace_read_only(tmp_path, tags, make_hmi):
    replay = Replay.load(record_bench_trace(tmp_path / "t.jsonl", HERE / "fixture_tags.yaml"))
    now = [0]
    link = TraceLink(replay, list(tags), clock=lambda: now[0])
    link.start()
    assert link.read_all()["Count_Limit"] == COUNT_LIMIT and link.read_all()["Motor_Run"] is False
    now[0] = 30_000_000          # scan 4: the motor runs
    assert link.read_all()["Motor_Run"] is True
    try:
        link.write("Cooling_Limit", 1.0)
        raise AssertionError("a trace link took a write")
    except ReadOnlyLink:
        pass
    hmi = make_hmi(link=link)
    assert not hmi.can_write

    async def go():
        async with serve(hmi) as c:
            csrf = await login(c, VIEWER)
            r = await c.post("/api/write", json={"tag": "Cooling_Limit", "value": 1},
                             headers={"Origin": origin(c), "X-CSRF-Token": csrf})
            assert r.status in (404, 405)
    asyncio.run(go())


def test_hmi_refuses_bad_texts_and_settings_before_building_the_model(tmp_path, capsys):
    """Checked before the suspension model's tables take their seconds: the HMI never gets to say it
    is preparing the model, which it says just before building the session."""
    def refused() -> str:
        out, err = capsys.readouterr()
        assert "preparing the suspension model" not in out
        return err

    texts = tmp_path / "texts.yaml"
    texts.write_text("ui:\n  nav.root: {sv: Start}\n")
    assert hmi_main(["--config", str(tmp_path / "u.yaml"), "--texts", str(texts)]) == 2
    err = refused()
    assert f"{texts}:2:" in err and "en" in err and "Traceback" not in err
    settings = tmp_path / "hmi.yaml"
    settings.write_text(DEFAULT_HMI.read_text().replace("class: warning", "class: urgent"))
    assert hmi_main(["--config", str(tmp_path / "u.yaml"), "--hmi-config", str(settings)]) == 2
    err = refused()
    assert str(settings) in err and "class" in err and "'fault', 'warning' or 'info'" in err
    texts.write_text(DEFAULT_TEXTS.read_text().replace("Stop_Reason:", "No_Such_Tag:"))
    assert hmi_main(["--config", str(tmp_path / "u.yaml"), "--texts", str(texts)]) == 2
    assert "No_Such_Tag" in refused()
    assert hmi_main(["--config", str(tmp_path / "u.yaml"), "--program", "no_such_program"]) == 2
    assert "no_such_program" in refused()


def test_a_bad_tls_pair_names_both_files(tmp_path, capsys):
    cert, key = tmp_path / "hmi.crt", tmp_path / "hmi.key"
    cert.write_text("not a certificate\n")
    key.write_text("not a key\n")
    for c, k, why in [(cert, key, "not a PEM certificate and its private key"),
                      (tmp_path / "none.crt", key, "No such file or directory")]:
        assert hmi_main(["--config", str(tmp_path / "u.yaml"), "--tls-cert", str(c), "--tls-key", str(k)]) == 2
        err = capsys.readouterr().err
        assert f"--tls-cert {c}, --tls-key {k}: {why}" in err, err
