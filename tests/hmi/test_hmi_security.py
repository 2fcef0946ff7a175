"""Nobody but a logged-in operator, on this origin, with the session's CSRF token, writes anything.

Every route is tried: the HTTP write and press routes, the websocket, a replayed request
with a stale session or token, a forged token, another origin, and the lab mode, which
has no write path at all. After each attempt the PLC must be untouched.
"""
from __future__ import annotations

import argparse
import asyncio
import json
import shutil
import ssl
import subprocess

import aiohttp
import pytest

from tests.hmi.conftest import OPERATOR, VIEWER, login, origin, serve

def run(coro):
    return asyncio.run(coro)


async def _pending_writes(hmi) -> list:
    await asyncio.sleep(0.05)  # let the memory PLC scan
    return hmi.link._pending


def _untouched(hmi) -> None:
    values = hmi.link.read_all()
    assert values["Cooling_Limit"] == 0.0 and values["Motor_Run"] is False
    assert not hmi.link._pending


async def _ws_attempt(client, csrf: str | None, msg: dict, origin_header: str | None = None) -> dict | None:
    """Send one websocket message; return the server's result, or None if it said nothing."""
    ws = await client.ws_connect("/ws", headers={"Origin": origin_header or origin(client)})
    hello = json.loads((await ws.receive(timeout=5)).data)
    assert hello["type"] == "hello"
    await ws.send_str(json.dumps({**msg, "id": 7, "csrf": csrf}))
    deadline = asyncio.get_running_loop().time() + 0.5
    while asyncio.get_running_loop().time() < deadline:
        try:
            m = await ws.receive(timeout=0.2)
        except asyncio.TimeoutError:
            continue
        if m.type == aiohttp.WSMsgType.TEXT and json.loads(m.data)["type"] == "result":
            await ws.close()
            return json.loads(m.data)
    await ws.close()
    return None


def test_operator_write_reaches_plc_and_is_audited(make_hmi):
    hmi = make_hmi()

    async def go():
        async with serve(hmi) as c:
            csrf = await login(c, OPERATOR)
            r = await c.post("/api/write", json={"tag": "Cooling_Limit", "value": "45"},
                             headers={"Origin": origin(c), "X-CSRF-Token": csrf})
            assert r.status == 200, await r.text()
            await asyncio.sleep(0.1)
            assert hmi.link.read_all()["Cooling_Limit"] == 45.0
            res = await _ws_attempt(c, csrf, {"type": "write", "tag": "Temp_1_High", "value": 30})
            assert res["ok"], res
    run(go())
    audit = hmi.audit.read()
    assert [(a["user"], a["tag"], a["old"], a["new"], a["via"]) for a in audit] == [
        ("olle", "Cooling_Limit", 0.0, 45.0, "http"), ("olle", "Temp_1_High", 0.0, 30.0, "websocket")]


def test_operator_press_runs_the_motor(make_hmi):
    hmi = make_hmi()

    async def go():
        async with serve(hmi) as c:
            csrf = await login(c, OPERATOR)
            r = await c.post("/api/press", json={"tag": "Start_Button"},
                             headers={"Origin": origin(c), "X-CSRF-Token": csrf})
            assert r.status == 200, await r.text()
            await asyncio.sleep(0.05)
            values = hmi.link.read_all()
            assert values["Motor_Run"] is True and values["Start_Button"] is False
    run(go())


def test_out_of_range_entry_is_refused_and_never_written(make_hmi):
    hmi = make_hmi()

    async def go():
        async with serve(hmi) as c:
            csrf = await login(c, OPERATOR)
            r = await c.post("/api/write", json={"tag": "Cooling_Limit", "value": 500},
                             headers={"Origin": origin(c), "X-CSRF-Token": csrf})
            assert r.status == 422
            assert "above the highest allowed, 120" in (await r.json())["message"]
            res = await _ws_attempt(c, csrf, {"type": "write", "tag": "Cooling_Limit", "value": -1})
            assert not res["ok"] and "below the lowest allowed" in res["message"]
            r = await c.post("/api/write", json={"tag": "Speed_Kmh", "value": 5},
                             headers={"Origin": origin(c), "X-CSRF-Token": csrf})
            assert r.status == 403
            await _pending_writes(hmi)
            _untouched(hmi)
    run(go())
    assert [a["result"] for a in hmi.audit.read()] == ["refused"] * 3


def test_anonymous_cannot_write_by_any_route(make_hmi):
    hmi = make_hmi()

    async def go():
        async with serve(hmi) as c:
            for route, body in (("/api/write", {"tag": "Cooling_Limit", "value": 40}),
                                ("/api/press", {"tag": "Start_Button"})):
                r = await c.post(route, json=body, headers={"Origin": origin(c), "X-CSRF-Token": "x"})
                assert r.status == 401
            with pytest.raises(aiohttp.WSServerHandshakeError):
                await c.ws_connect("/ws", headers={"Origin": origin(c)})
            assert (await c.get("/api/session")).status == 401
            assert (await c.get("/api/panel")).status == 401
            r = await c.get("/hmi", allow_redirects=False)
            assert r.status == 302
            await _pending_writes(hmi)
            _untouched(hmi)
    run(go())


def test_viewer_cannot_write_by_any_route(make_hmi):
    hmi = make_hmi()

    async def go():
        async with serve(hmi) as c:
            csrf = await login(c, VIEWER)
            info = await (await c.get("/api/session")).json()
            assert info["role"] == "viewer" and info["can_write"] is False
            for route, body in (("/api/write", {"tag": "Cooling_Limit", "value": 40}),
                                ("/api/press", {"tag": "Start_Button"})):
                r = await c.post(route, json=body, headers={"Origin": origin(c), "X-CSRF-Token": csrf})
                assert r.status == 403 and "viewer" in (await r.json())["message"]
            for msg in ({"type": "write", "tag": "Cooling_Limit", "value": 40},
                        {"type": "press", "tag": "Start_Button"}):
                res = await _ws_attempt(c, csrf, msg)
                assert res["ok"] is False and "read-only" in res["message"]
            await _pending_writes(hmi)
            _untouched(hmi)
    run(go())


def test_forged_stale_and_cross_origin_requests_are_refused(make_hmi):
    hmi = make_hmi()

    async def go():
        async with serve(hmi) as c:
            csrf = await login(c, OPERATOR)
            cookie = c.session.cookie_jar.filter_cookies(c.make_url("/"))["camdrum_session"].value
            body = {"tag": "Cooling_Limit", "value": 40}
            # forged and missing CSRF tokens
            for token in ("forged-token", "", None):
                headers = {"Origin": origin(c)} | ({"X-CSRF-Token": token} if token is not None else {})
                r = await c.post("/api/write", json=body, headers=headers)
                assert r.status == 403 and "CSRF" in (await r.json())["message"]
            res = await _ws_attempt(c, "forged-token", {"type": "write", **body})
            assert res["ok"] is False and "CSRF" in res["message"]
            # another site's page: wrong Origin, on HTTP and on the websocket handshake
            r = await c.post("/api/write", json=body, headers={"Origin": "http://evil.example", "X-CSRF-Token": csrf})
            assert r.status == 403
            r = await c.post("/api/write", json=body, headers={"X-CSRF-Token": csrf})
            assert r.status == 403
            with pytest.raises(aiohttp.WSServerHandshakeError):
                await c.ws_connect("/ws", headers={"Origin": "http://evil.example"})
            # log out, then replay the captured request: session and token are both stale
            r = await c.post("/logout", headers={"Origin": origin(c), "X-CSRF-Token": csrf})
            assert r.status == 200
            c.session.cookie_jar.update_cookies({"camdrum_session": cookie})
            r = await c.post("/api/write", json=body, headers={"Origin": origin(c), "X-CSRF-Token": csrf})
            assert r.status == 401
            # a made-up session cookie
            c.session.cookie_jar.update_cookies({"camdrum_session": "A" * 43})
            r = await c.post("/api/write", json=body, headers={"Origin": origin(c), "X-CSRF-Token": csrf})
            assert r.status == 401
            await _pending_writes(hmi)
            _untouched(hmi)
    run(go())


def test_csrf_token_of_one_session_does_not_work_in_another(make_hmi):
    hmi = make_hmi()

    async def go():
        async with serve(hmi) as a, serve(hmi) as b:
            csrf_a = await login(a, OPERATOR)
            await login(b, OPERATOR)
            r = await b.post("/api/write", json={"tag": "Cooling_Limit", "value": 40},
                             headers={"Origin": origin(b), "X-CSRF-Token": csrf_a})
            assert r.status == 403
    run(go())


def test_lab_mode_has_no_write_path(make_hmi):
    hmi = make_hmi(lab=True)

    async def go():
        async with serve(hmi) as c:
            csrf = await login(c, OPERATOR)   # even an operator is a viewer in the lab
            info = await (await c.get("/api/session")).json()
            assert info["can_write"] is False and info["lab"] is True
            routes = {r.resource.canonical for r in c.app.router.routes() if r.method == "POST"}
            assert routes == {"/login", "/logout"}
            for route in ("/api/write", "/api/press"):
                r = await c.post(route, json={"tag": "Cooling_Limit", "value": 40},
                                 headers={"Origin": origin(c), "X-CSRF-Token": csrf})
                assert r.status in (404, 405)
            res = await _ws_attempt(c, csrf, {"type": "write", "tag": "Cooling_Limit", "value": 40})
            assert res is None   # ignored: no reply, nothing written
            await _pending_writes(hmi)
            _untouched(hmi)
    run(go())
    assert any(e["event"] == "write ignored in lab mode" for e in hmi.security_log.read())


def test_login_rate_limit(make_hmi):
    hmi = make_hmi()

    async def go():
        async with serve(hmi) as c:
            for _ in range(5):
                r = await c.post("/login", json={"user": "olle", "password": "wrong"}, headers={"Origin": origin(c)})
                assert r.status == 401
            r = await c.post("/login", json={"user": "olle", "password": OPERATOR[1]}, headers={"Origin": origin(c)})
            assert r.status == 429 and int(r.headers["Retry-After"]) > 0
    run(go())


def test_cookie_flags_and_security_headers(make_hmi):
    hmi = make_hmi()

    async def go():
        async with serve(hmi) as c:
            r = await c.post("/login", json={"user": OPERATOR[0], "password": OPERATOR[1]},
                             headers={"Origin": origin(c)})
            cookie = r.headers["Set-Cookie"]
            assert "HttpOnly" in cookie and "SameSite=Strict" in cookie and "Path=/" in cookie
            r2 = await c.post("/login", json={"user": OPERATOR[0], "password": OPERATOR[1]},
                              headers={"Origin": origin(c)})
            assert r2.cookies["camdrum_session"].value != r.cookies["camdrum_session"].value
            page = await c.get("/hmi")
            assert page.status == 200
            assert "frame-ancestors 'none'" in page.headers["Content-Security-Policy"]
            r = await c.post("/login", json={"user": OPERATOR[0], "password": OPERATOR[1]},
                             headers={"Origin": "http://evil.example"})
            assert r.status == 403
    run(go())


def test_cookie_is_secure_under_tls(make_hmi):
    hmi = make_hmi()
    hmi.tls = True

    async def go():
        async with serve(hmi) as c:
            r = await c.post("/login", json={"user": OPERATOR[0], "password": OPERATOR[1]},
                             headers={"Origin": origin(c)})
            assert "Secure" in r.headers["Set-Cookie"]
    run(go())


def test_logout_closes_the_open_websocket(make_hmi):
    hmi = make_hmi()

    async def go():
        async with serve(hmi) as c:
            csrf = await login(c, VIEWER)
            ws = await c.ws_connect("/ws", headers={"Origin": origin(c)})
            await ws.receive(timeout=5)
            r = await c.post("/logout", headers={"Origin": origin(c), "X-CSRF-Token": csrf})
            assert r.status == 200
            for _ in range(20):
                m = await ws.receive(timeout=2)
                if m.type in (aiohttp.WSMsgType.CLOSE, aiohttp.WSMsgType.CLOSED):
                    break
            assert ws.closed or m.type in (aiohttp.WSMsgType.CLOSE, aiohttp.WSMsgType.CLOSED)
            assert not hmi.sockets
    run(go())


@pytest.mark.skipif(shutil.which("openssl") is None, reason="openssl is not installed to make a test certificate")
def test_tls_serves_https_with_a_secure_cookie(make_hmi, tmp_path):
    from hmi.background import BackgroundServer
    from hmi.server import _ssl_context, make_app

    cert, key = tmp_path / "c.pem", tmp_path / "k.pem"
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1", "-subj", "/CN=127.0.0.1",
                    "-keyout", str(key), "-out", str(cert)], check=True, capture_output=True, timeout=60)
    ctx = _ssl_context(argparse.Namespace(tls_cert=str(cert), tls_key=str(key)))
    hmi = make_hmi()
    hmi.tls = True

    async def go(url):
        client_ctx = ssl.create_default_context(cafile=str(cert))
        client_ctx.check_hostname = False
        async with aiohttp.ClientSession() as s:
            r = await s.post(url + "/login", json={"user": OPERATOR[0], "password": OPERATOR[1]},
                             headers={"Origin": url}, ssl=client_ctx)
            assert r.status == 200 and "Secure" in r.headers["Set-Cookie"]
            assert r.headers["Strict-Transport-Security"].startswith("max-age=")   # HSTS under TLS
            with pytest.raises(aiohttp.ClientError):
                await s.get(url.replace("https", "http") + "/")    # no plain HTTP on the TLS port
    with BackgroundServer(make_app(hmi), ssl_context=ctx) as url:
        assert url.startswith("https://")
        asyncio.run(go(url))



async def _press_then_vanish(base: str, hmi) -> None:
    """Log in, press Start over the websocket, and drop the connection while the press waits for the PLC."""
    async with aiohttp.ClientSession(cookie_jar=aiohttp.CookieJar(unsafe=True)) as c:   # unsafe: an IP address
        r = await c.post(base + "/login", json={"user": OPERATOR[0], "password": OPERATOR[1]}, headers={"Origin": base})
        assert r.status == 200
        csrf = (await (await c.get(base + "/api/session")).json())["csrf"]
        ws = await c.ws_connect(base + "/ws", headers={"Origin": base})
        await ws.receive(timeout=5)                                         # hello
        await ws.send_str(json.dumps({"type": "press", "tag": "Start_Button", "id": 1, "csrf": csrf}))
        for _ in range(500):                                                # until the button is down
            if hmi.link.read_all()["Start_Button"]:
                break
            await asyncio.sleep(0.002)
        ws._response.connection.transport.abort()                           # the tab is gone: no closing handshake
        await asyncio.sleep(1.0)


@pytest.fixture
def waiting_press(make_hmi):
    """An HMI whose Start press waits 0.3 s for an answer that never comes."""
    from hmi.hmi_config import PressCheck

    hmi = make_hmi()
    hmi.config.press_checks["Start_Button"] = PressCheck(done=["Stop_Button == true"], within_s=0.3)
    return hmi


def test_a_page_gone_while_its_press_waits_costs_no_traceback(waiting_press, caplog):
    """As `camdrum hmi` serves: the press runs to its end, is audited, and its answer has nowhere to go."""
    import logging

    from hmi.background import BackgroundServer
    from hmi.server import make_app

    hmi = waiting_press
    with caplog.at_level(logging.ERROR), BackgroundServer(make_app(hmi)) as url:
        run(_press_then_vanish(url, hmi))
    assert [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR] == []
    assert hmi.link.read_all()["Start_Button"] is False
    assert [a["outcome"] for a in hmi.audit.read() if a.get("tag") == "Start_Button"] == ["unconfirmed"]


def test_a_press_cut_short_still_releases_the_button_and_is_audited(waiting_press):
    """A server that cancels the handler of a lost connection (aiohttp's test server does; so does a shutdown)."""
    hmi = waiting_press

    async def go():
        async with serve(hmi) as c:
            await _press_then_vanish(origin(c), hmi)
    run(go())
    assert hmi.link.read_all()["Start_Button"] is False                    # released, not held for ever
    assert [a["outcome"] for a in hmi.audit.read() if a.get("tag") == "Start_Button"] == ["interrupted"]
