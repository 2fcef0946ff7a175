"""`camdrum hmi`: the technician's panel in the browser.

One aiohttp application serves the login page, the panel's screens and a websocket
that pushes changed values (≤ 10 Hz), trend samples and alarms. Writes go through one
path whatever the route (HTTP or websocket): `HmiServer.write`, `.press` and
`.acknowledge` check the per-session write rate, the session's role, the CSRF token
bound to the session, the tag's access and limits, then queue the write and record it
in the audit log. In `--lab` mode the write routes are not registered at all and
websocket write messages are dropped: a one-way view for IT.

Nothing a client sends can stall the others or fill the disk: password checks run
off the event loop, a bounded number at a time; logins are throttled per (user,
address) with a global back-off; every body is parsed strictly (`hmi.requests`);
refusals are logged as counted, rate-limited events with clipped fields
(`hmi.log_limits`); and the log files are capped (`hmi.logbook`).
"""
from __future__ import annotations

import argparse
import asyncio
import getpass
import json
import ssl
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from aiohttp import WSMsgType, web

from hmi import press_checks
from hmi.alarms import AlarmMonitor
from hmi.entry import EntryRefused, check_pair, parse_entry, tag_type, writable
from hmi.hash_pool import HashPool, HashPoolBusy
from hmi.hmi_config import DEFAULT_PATH as DEFAULT_HMI_CONFIG, HmiConfig, load_hmi_config
from hmi.http_security import SECURITY_HEADERS, install_security_headers, same_origin
from hmi.log_limits import CountedEvents, clip, clipped
from hmi.logbook import AppendLog
from hmi.ladder_view import add_live_routes
from hmi.panel import panel, program_info
from hmi.plc_link import ChangeFeed, PlcLink
from hmi.programs import Entry, ProgramLibrary, ProgramRefused
from hmi.requests import (AckBody, BadRequest, ChooseBody, LoginBody, PressBody, SaveBody, WriteBody, WsMessage,
                          parse)
from hmi.run_state import RunState
from hmi.sessions import Session, SessionTable
from hmi.texts import DEFAULT_PATH as DEFAULT_TEXTS, Texts, load_texts
from hmi.throttle import LoginLimiter, WriteLimiter
from hmi.trends import TrendBuffer
from hmi.users import Role, UserStore, add_user
from plc.comm import cli as comm_cli
from plc.errors import PLCError

__all__ = ["HmiServer", "make_app", "main", "SECURITY_HEADERS", "STATIC"]

STATIC = Path(__file__).with_name("static")
COOKIE = "camdrum_session"
HMI_KEY: web.AppKey["HmiServer"] = web.AppKey("hmi", object)
PUSH_PERIOD_S = 0.1
"""Push at most 10 times a second: a page never polls, and a busy PLC cannot flood it."""
PRESS_SCANS = 2
"""A push button stays pressed for at least this many PLC cycles, so the program sees it."""
HOUSEKEEPING_S = 30.0
"""How often idle sessions are dropped and the counts of suppressed log records written."""
MAX_BODY = 16 * 1024
PROGRAM_TAGS = frozenset({"Count_Limit"})
"""Writable tags that belong to the loaded test program: changed only through the library."""


@dataclass
class HmiServer:
    link: PlcLink
    users: UserStore
    config: HmiConfig
    state_dir: Path
    lab: bool = False
    tls: bool = False
    texts: Texts | None = None
    wall_clock: Callable[[], int] = time.time_ns
    mono_clock: Callable[[], int] = time.monotonic_ns
    hash_workers: int = 1
    sessions: SessionTable = field(init=False)
    limiter: LoginLimiter = field(init=False)
    audit: AppendLog = field(init=False)
    alarms: AlarmMonitor = field(init=False)
    trends: TrendBuffer = field(init=False)

    def __post_init__(self):
        self.state_dir = Path(self.state_dir)
        self.tags = {t.name: t for t in self.link.tags}
        if self.texts is None:
            self.texts = load_texts(DEFAULT_TEXTS, set(self.tags))
        self.sessions = SessionTable(self.state_dir / "sessions.sqlite", self.wall_clock, self.users.role)
        self.limiter = LoginLimiter(self.mono_clock, known=self.sessions.known)
        self.write_rate = WriteLimiter(self.mono_clock)
        self.hashing = HashPool(workers=self.hash_workers)
        self.audit = AppendLog(self.state_dir / "audit.jsonl")
        self.security_log = AppendLog(self.state_dir / "security.jsonl")
        self.refusals = CountedEvents(self.audit, self.wall_clock)
        self.security_events = CountedEvents(self.security_log, self.wall_clock)
        self.alarms = AlarmMonitor(self.config.alarms, AppendLog(self.state_dir / "alarms.jsonl"), self.wall_clock)
        trend_tags = [self.config.trends.speed, *self.config.trends.temperatures]
        self.trends = TrendBuffer(trend_tags, int(self.config.trends.window_s / PUSH_PERIOD_S))
        self.feed = ChangeFeed(self.link)
        self.buttons = set(self.config.buttons)
        self.sockets: dict[web.WebSocketResponse, str] = {}
        """Open pages and the session token each belongs to."""
        self._pairs = {p.lower: p for p in self.config.limit_pairs} | {p.upper: p for p in self.config.limit_pairs}
        self.library = ProgramLibrary(self.state_dir / "programs", self.wall_clock)
        self.run_state = RunState()
        self.derived: dict[str, Any] = {}
        """The run state and what stopped the bench, derived from the PLC's values (`hmi.run_state`)."""
        self.loaded_id = next((e.id for e in self.library.entries() if e.program == self.link.program), None)
        self.pending: Entry | None = None
        """A program chosen while the drum turns: loaded once it stands still."""

    @property
    def can_write(self) -> bool:
        return not self.lab and not self.link.read_only

    def log_security(self, event: str, remote: str, **fields: Any) -> None:
        """A security event a client can cause at will: counted, at most a few records a minute per kind and address."""
        self.security_events.record((event, remote), {"t_ns": self.wall_clock(), "event": event, "remote": remote, **fields})

    # -- the one write path -------------------------------------------------------

    def refuse(self, session: Session | None, remote: str, via: str, tag: Any, raw: Any,
               why: tuple) -> dict:
        """`why`: (HTTP status, message) or (status, message, {sv, en}: the words for the panel)."""
        status, message, *say = why
        self.refusals.record(("refused", remote), {
            "t_ns": self.wall_clock(), "user": session.user if session else None,
            "role": session.role.value if session else None, "remote": remote, "via": via, "tag": tag,
            "requested": raw, "result": "refused", "status": status, "reason": message})
        out = {"ok": False, "status": status, "message": clip(message)}
        return out | {"say": say[0]} if say else out

    def _gate(self, session: Session | None, csrf: Any, remote: str) -> tuple | None:
        """Why this client may not write anything now (HTTP status, message, {sv, en}), or None if it may."""
        if not self.can_write:
            return 403, "this HMI is a read-only view", {"sv": "Den här panelen är bara en vy", "en": "This panel is a read-only view"}
        if not self.write_rate.allow(session.token if session else f"addr:{remote}"):
            return (429, f"too many writes: at most {self.write_rate.rate:g} a second",
                    {"sv": f"För många ändringar: högst {self.write_rate.rate:g} i sekunden",
                     "en": f"Too many changes: at most {self.write_rate.rate:g} a second"})
        if session is None:
            return 401, "not logged in", {"sv": "Inte inloggad", "en": "Not logged in"}
        if not session.role.operates:
            return (403, f"user {session.user} is a {session.role.value}: read-only",
                    {"sv": f"{session.user} är betraktare och kan inte ändra något",
                     "en": f"{session.user} is a viewer and cannot change anything"})
        if not session.csrf_ok(csrf):
            return (403, "stale or missing CSRF token: reload the page",
                    {"sv": "Sidan är för gammal: ladda om den", "en": "The page is stale: reload it"})
        return None

    def check_write(self, session: Session | None, csrf: Any, tag: Any, remote: str = "?") -> tuple[int, str] | None:
        """Why this session may not write `tag` now (HTTP status, message), or None if it may."""
        why = self._gate(session, csrf, remote)
        if why:
            return why
        if not isinstance(tag, str) or tag not in self.tags:
            return 404, f"unknown tag {clip(tag, 40)!r}"
        if not writable(self.tags[tag]):
            return 403, f"{tag} is read-only"
        if tag in PROGRAM_TAGS:
            return (409, f"{tag} belongs to the test program: choose or edit a program in the library",
                    {"sv": "Varvgränsen hör till programmet: ändra den i programbiblioteket",
                     "en": "The count limit belongs to the program: change it in the program library"})
        return None

    def write(self, session: Session | None, csrf: Any, tag: Any, raw: Any, remote: str, via: str) -> dict:
        why = self.check_write(session, csrf, tag, remote)
        if why is None and tag in self.buttons:
            why = 422, f"{tag} is a push button: press it"
        if why:
            return self.refuse(session, remote, via, tag, raw, why)
        current = self.link.read_all()
        try:
            value = parse_entry(self.tags[tag], raw)
            pair = self._pairs.get(tag)
            if pair is not None:
                lower = value if tag == pair.lower else current.get(pair.lower)
                upper = value if tag == pair.upper else current.get(pair.upper)
                check_pair(self.tags[pair.lower], self.tags[pair.upper], lower, upper)
        except EntryRefused as exc:
            return self.refuse(session, remote, via, tag, raw, (422, str(exc)))
        try:
            self.link.write(tag, value)
        except (PLCError, ValueError, KeyError) as exc:   # the CPU checks again: defence in depth
            return self.refuse(session, remote, via, tag, raw, (422, str(exc)))
        self.audit.append(clipped({"t_ns": self.wall_clock(), "user": session.user, "role": session.role.value,
                                   "remote": remote, "via": via, "tag": tag, "old": current.get(tag), "new": value,
                                   "result": "written"}))
        return {"ok": True, "status": 200, "message": f"{tag} := {value}", "value": value}

    async def press(self, session: Session | None, csrf: Any, tag: Any, remote: str, via: str) -> dict:
        """A push button: true for at least PRESS_SCANS cycles, then false; then, if configured, the PLC's answer."""
        why = self.check_write(session, csrf, tag, remote)
        if why is None and (tag not in self.buttons or tag_type(self.tags[tag]) != "Bool"):
            why = 422, f"{tag} is not a push button"
        if why:
            return self.refuse(session, remote, via, tag, "press", why)
        # the page's connection may drop while this waits (and a server may cancel it): the button is
        # released and the press audited whatever happens
        result = {"outcome": "interrupted"}
        start = self.link.scan_count()
        self.link.write(tag, True)
        try:
            try:
                deadline = self.mono_clock() + 2_000_000_000
                while self.link.scan_count() < start + PRESS_SCANS and self.mono_clock() < deadline:
                    await asyncio.sleep(0.005)
                scanned = self.link.scan_count() >= start + PRESS_SCANS
            finally:
                self.link.write(tag, False)
            if not scanned:
                result = {"ok": False, "status": 503, "outcome": "not scanning", "message": "the PLC is not scanning"}
            elif tag in self.config.press_checks:
                result = await press_checks.outcome(tag, self.config.press_checks[tag], self.link, self.mono_clock)
            else:
                result = {"ok": True, "status": 200, "outcome": "pressed", "message": f"{tag} pressed",
                          "say": {"sv": "Skickat till PLC:n", "en": "Sent to the PLC"}}
        finally:
            self.audit.append({"t_ns": self.wall_clock(), "user": session.user, "role": session.role.value,
                               "remote": remote, "via": via, "tag": tag, "old": False, "new": "pressed",
                               "result": "written", "outcome": result["outcome"]})
        return result

    async def acknowledge(self, session: Session | None, csrf: Any, alarm: Any, remote: str, via: str) -> dict:
        why = self._gate(session, csrf, remote)
        if why:
            return self.refuse(session, remote, via, None, {"acknowledge": alarm}, why)
        try:
            records = self.alarms.acknowledge(alarm, session.user)
        except KeyError as exc:
            return self.refuse(session, remote, via, None, {"acknowledge": alarm}, (404, str(exc.args[0])))
        self.audit.append({"t_ns": self.wall_clock(), "user": session.user, "role": session.role.value,
                           "remote": remote, "via": via, "acknowledged": [r["alarm"] for r in records],
                           "result": "written"})
        if records:
            await self.broadcast({"type": "alarms", "events": records, "standing": self.alarms.standing()})
        return {"ok": True, "status": 200, "message": f"{len(records)} acknowledged", "acknowledged": len(records)}

    # -- the program library ------------------------------------------------------

    def library_state(self) -> dict:
        return {"programs": [e.as_dict() for e in self.library.entries()], "loaded": self.loaded_id,
                "pending": self.pending.id if self.pending else None,
                "program": program_info(self.link.program)}

    def _still(self) -> bool:
        """The drum stands and the program is not active: a program may be loaded."""
        values = self.feed.current or self.link.read_all()
        return self.derived.get("Bench_State", "stopped") not in ("running", "stopping") and \
            not values.get("Program_Active") and abs(values.get("Drive_Output_Hz") or 0.0) <= 0.2

    def _load(self, entry: Entry) -> None:
        self.link.load_program(entry.program)
        self.loaded_id, self.pending = entry.id, None

    async def choose(self, session: Session | None, csrf: Any, program_id: Any, remote: str, via: str) -> dict:
        """Load a library program into the PLC now, or, while the drum turns, once it stands still."""
        why = self._gate(session, csrf, remote)
        if why:
            return self.refuse(session, remote, via, None, {"choose": program_id}, why)
        try:
            entry = self.library.get(program_id)
        except KeyError as exc:
            return self.refuse(session, remote, via, None, {"choose": program_id}, (404, str(exc.args[0])))
        result = self._queue_or_load(entry)
        self.audit.append({"t_ns": self.wall_clock(), "user": session.user, "role": session.role.value,
                           "remote": remote, "via": via, "program": entry.id, "version": entry.version,
                           "result": "written", "outcome": result["outcome"]})
        await self.broadcast({"type": "library", **self.library_state()})
        return result

    def _queue_or_load(self, entry: Entry) -> dict:
        name = entry.program.name
        if self._still():
            self._load(entry)
            return {"ok": True, "status": 200, "outcome": "loaded", "message": f"loaded {name}",
                    "say": {"sv": f"Laddat: {name}", "en": f"Loaded: {name}"}}
        self.pending = entry
        return {"ok": True, "status": 202, "outcome": "pending", "message": f"{name} waits for a stop",
                "say": {"sv": f"Väntar på stopp: {name} laddas när trumman står still",
                        "en": f"Waiting for a stop: {name} is loaded once the drum stands still"}}

    async def save_program(self, session: Session | None, csrf: Any, program_id: Any, data: Any,
                           remote: str, via: str) -> dict:
        """An engineer's save: checked field by field, then a new version (or a new program)."""
        why = self._gate(session, csrf, remote)
        if why is None and session.role is not Role.engineer:
            why = (403, f"user {session.user} is an {session.role.value}: only an engineer edits programs",
                   {"sv": "Bara en ingenjör kan ändra program", "en": "Only an engineer can change programs"})
        if why:
            return self.refuse(session, remote, via, None, {"save": program_id}, why)
        try:
            entry = self.library.save(data, session.user, program_id)
        except ProgramRefused as exc:
            refused = self.refuse(session, remote, via, None, {"save": program_id}, (
                422, str(exc), {"sv": "; ".join(e["sv"] for e in exc.errors), "en": "; ".join(e["en"] for e in exc.errors)}))
            return refused | {"errors": exc.errors}
        except KeyError as exc:
            return self.refuse(session, remote, via, None, {"save": program_id}, (404, str(exc.args[0])))
        self.audit.append({"t_ns": self.wall_clock(), "user": session.user, "role": session.role.value,
                           "remote": remote, "via": via, "saved": entry.id, "version": entry.version,
                           "result": "written"})
        result = {"ok": True, "status": 200, "outcome": "saved", "id": entry.id, "version": entry.version,
                  "message": f"saved {entry.id} version {entry.version}",
                  "say": {"sv": f"Sparat: {entry.program.name}, version {entry.version}",
                          "en": f"Saved: {entry.program.name}, version {entry.version}"}}
        if entry.id == self.loaded_id or (self.pending and entry.id == self.pending.id):
            loaded = self._queue_or_load(entry)     # the loaded program changes only while the drum stands
            result |= {"outcome": loaded["outcome"],
                       "say": {k: result["say"][k] + ". " + loaded["say"][k] for k in ("sv", "en")}}
        await self.broadcast({"type": "library", **self.library_state()})
        return result

    # -- pushing ------------------------------------------------------------------

    def hello(self, session: Session) -> dict:
        return {"type": "hello", "user": session.user, "role": session.role.value,
                "can_write": self.can_write and session.role.operates,
                "values": self.feed.current | self.derived, "trends": self.trends.snapshot(),
                "library": self.library_state(),
                "alarms": {"standing": self.alarms.standing(), "history": self.alarms.history()}}

    def sample(self) -> list[dict]:
        """One push: the changed values, a trend sample, and alarm transitions."""
        changed = self.feed.poll()
        derived = self.run_state.derive(self.feed.current)
        changed |= {k: v for k, v in derived.items() if self.derived.get(k, ...) != v}
        self.derived = derived
        now = self.wall_clock()
        out = [{"type": "values", "t_ns": now, "values": changed}] if changed else []
        out.append({"type": "trend", **self.trends.add(now, self.feed.current)})
        events = self.alarms.update(changed, self.feed.current | derived)
        if events:
            out.append({"type": "alarms", "events": events, "standing": self.alarms.standing()})
        if self.pending is not None and self._still():
            self._load(self.pending)
            out.append({"type": "library", **self.library_state()})
        return out

    async def broadcast(self, message: dict) -> None:
        text = json.dumps(message, default=_jsonable)
        for ws in list(self.sockets):
            try:
                await ws.send_str(text)
            except (ConnectionError, RuntimeError):
                self.sockets.pop(ws, None)

    async def push_loop(self) -> None:
        housekeeping = self.mono_clock()
        while True:
            messages = [json.dumps(m, default=_jsonable) for m in self.sample()]
            for ws, token in list(self.sockets.items()):
                s = self.sessions.alive(token)
                if s is None:   # logged out or idled out: the page goes dark
                    self.sockets.pop(ws, None)
                    await ws.close(code=4001, message=b"session ended")
                    continue
                if s.role is Role.viewer:   # a viewer watching a long run stays logged in while the page is live
                    self.sessions.touch(s)
                for m in messages:
                    try:
                        await ws.send_str(m)
                    except (ConnectionError, RuntimeError):
                        self.sockets.pop(ws, None)
                        break
            if self.mono_clock() - housekeeping >= HOUSEKEEPING_S * 1e9:
                housekeeping = self.mono_clock()
                self.sessions.expire()
                self.refusals.flush(self.wall_clock())
                self.security_events.flush(self.wall_clock())
            await asyncio.sleep(PUSH_PERIOD_S)

    def close(self) -> None:
        self.refusals.flush()
        self.security_events.flush()
        for log in (self.audit, self.security_log, self.alarms.log):
            log.flush()
        self.hashing.close()
        self.sessions.close_db()


def _jsonable(v: Any) -> Any:
    if isinstance(v, (bool, int, float, str)) or v is None:
        return v
    return repr(v)


# -- HTTP ---------------------------------------------------------------------------

def _remote(request: web.Request) -> str:
    return request.remote or "?"


def _session(request: web.Request) -> Session | None:
    return request.app[HMI_KEY].sessions.get(request.cookies.get(COOKIE))


async def _text(request: web.Request) -> str:
    """The body as text; bytes that are not UTF-8 become U+FFFD (and then fail as JSON), never an exception."""
    return (await request.read()).decode("utf-8", errors="replace")


def _reply(result: dict) -> web.Response:
    headers = {"Retry-After": "1"} if result["status"] == 429 else None
    return web.json_response({k: v for k, v in result.items() if k != "status"}, status=result["status"],
                             headers=headers)


def make_app(hmi: HmiServer) -> web.Application:
    """The web application; the write routes exist only when the HMI can write."""
    app = web.Application(client_max_size=MAX_BODY)
    app[HMI_KEY] = hmi
    install_security_headers(app, hmi.tls)

    def not_logged_in() -> web.Response:
        return web.json_response({"ok": False, "message": "not logged in"}, status=401)

    async def page(request: web.Request) -> web.StreamResponse:
        if _session(request) is None:
            raise web.HTTPFound("/")
        return web.FileResponse(STATIC / "hmi.html")

    async def login_page(request: web.Request) -> web.StreamResponse:
        if _session(request) is not None:
            raise web.HTTPFound("/hmi")
        return web.FileResponse(STATIC / "login.html")

    async def login(request: web.Request) -> web.Response:
        remote = _remote(request)
        if not same_origin(request):
            hmi.log_security("cross-origin login refused", remote, origin=request.headers.get("Origin"))
            return web.json_response({"ok": False, "message": "cross-origin login refused"}, status=403)
        try:
            body = parse(LoginBody, await _text(request))
        except web.HTTPRequestEntityTooLarge:
            hmi.log_security("bad login request", remote, reason="body too large")
            return web.json_response({"ok": False, "message": f"body larger than {MAX_BODY} bytes"}, status=413)
        except BadRequest as exc:
            hmi.log_security("bad login request", remote, reason=exc.message)
            return web.json_response({"ok": False, "message": exc.message}, status=exc.status)
        user = body.user
        wait = hmi.limiter.retry_after_s(remote, user)
        if wait:
            hmi.log_security("login throttled", remote, user=user)
            return web.json_response({"ok": False, "message": f"too many failed logins: wait {wait} s"},
                                     status=429, headers={"Retry-After": str(wait)})
        try:
            role = await hmi.hashing.run(hmi.users.verify, user, body.password,
                                         priority=hmi.sessions.known(user, remote))
        except HashPoolBusy as exc:
            hmi.log_security("login busy", remote, user=user)
            return web.json_response({"ok": False, "message": str(exc)}, status=503, headers={"Retry-After": "1"})
        if role is None:
            hmi.limiter.failed(remote, user)
            hmi.log_security("login failed", remote, user=user)
            return web.json_response({"ok": False, "message": "wrong user name or password"}, status=401)
        hmi.limiter.succeeded(remote, user)
        old = request.cookies.get(COOKIE)
        if old:
            hmi.sessions.close(old)  # a fresh token on every login: no session fixation
        s = hmi.sessions.open(user, role, remote)
        hmi.log_security("login", remote, user=user, role=role.value)
        resp = web.json_response({"ok": True, "role": role.value})
        resp.set_cookie(COOKIE, s.token, httponly=True, samesite="Strict", secure=hmi.tls, path="/")
        return resp

    async def logout(request: web.Request) -> web.Response:
        s = _session(request)
        if s is None or not same_origin(request) or not s.csrf_ok(request.headers.get("X-CSRF-Token")):
            return web.json_response({"ok": False, "message": "not logged in or bad CSRF token"}, status=403)
        hmi.sessions.close(s.token)
        resp = web.json_response({"ok": True})
        resp.del_cookie(COOKIE, path="/")
        return resp

    async def session_info(request: web.Request) -> web.Response:
        s = _session(request)
        if s is None:
            return not_logged_in()
        return web.json_response({"ok": True, "user": s.user, "role": s.role.value, "csrf": s.csrf,
                                  "lab": hmi.lab, "can_write": hmi.can_write and s.role.operates,
                                  "can_edit": hmi.can_write and s.role is Role.engineer})

    async def panel_route(request: web.Request) -> web.Response:
        s = _session(request)
        if s is None:
            return not_logged_in()
        return web.json_response(panel(hmi.link.tags, hmi.config, hmi.texts, program_info(hmi.link.program),
                                       hmi.can_write and s.role.operates, PUSH_PERIOD_S))

    async def library_route(request: web.Request) -> web.Response:
        if _session(request) is None:
            return not_logged_in()
        return web.json_response(hmi.library_state())

    async def alarms_route(request: web.Request) -> web.Response:
        if _session(request) is None:
            return not_logged_in()
        return web.json_response({"standing": hmi.alarms.standing(), "history": hmi.alarms.history()})

    async def _body(request: web.Request, model, s: Session | None):
        """The parsed body, or the refusal's reply (every refused write is audited)."""
        remote = _remote(request)
        if not same_origin(request):
            return None, _reply(hmi.refuse(s, remote, "http", None, None, (403, "cross-origin request refused")))
        try:
            text = await _text(request)
            return parse(model, text), None
        except web.HTTPRequestEntityTooLarge:
            return None, _reply(hmi.refuse(s, remote, "http", None, None, (413, f"body larger than {MAX_BODY} bytes")))
        except BadRequest as exc:
            return None, _reply(hmi.refuse(s, remote, "http", None, text, (exc.status, exc.message)))

    def write_route(model, act):
        """A state-changing route: same origin, a strictly parsed body, then the one write path."""
        async def route(request: web.Request) -> web.Response:
            s = _session(request)
            body, refused = await _body(request, model, s)
            if refused:
                return refused
            result = act(s, request.headers.get("X-CSRF-Token"), body, _remote(request))
            return _reply(await result if asyncio.iscoroutine(result) else result)
        return route

    async def websocket(request: web.Request) -> web.StreamResponse:
        s = _session(request)
        if s is None or not same_origin(request):
            hmi.log_security("websocket refused", _remote(request), origin=request.headers.get("Origin"))
            raise web.HTTPForbidden(text="log in first; same origin only")
        ws = web.WebSocketResponse(heartbeat=20, max_msg_size=MAX_BODY)
        await ws.prepare(request)
        await ws.send_str(json.dumps(hmi.hello(s), default=_jsonable))
        hmi.sockets[ws] = s.token
        try:
            async for msg in ws:
                if msg.type == WSMsgType.TEXT:
                    await _on_message(hmi, ws, request, msg.data)
        finally:
            hmi.sockets.pop(ws, None)
        return ws

    app.router.add_get("/", login_page)
    app.router.add_get("/hmi", page)
    app.router.add_post("/login", login)
    app.router.add_post("/logout", logout)
    app.router.add_get("/api/session", session_info)
    app.router.add_get("/api/panel", panel_route)
    app.router.add_get("/api/alarms", alarms_route)
    app.router.add_get("/api/programs", library_route)
    app.router.add_get("/ws", websocket)
    add_live_routes(app, hmi.link, _session, STATIC)
    if hmi.can_write:
        app.router.add_post("/api/write", write_route(
            WriteBody, lambda s, csrf, body, remote: hmi.write(s, csrf, body.tag, body.value, remote, "http")))
        app.router.add_post("/api/press", write_route(
            PressBody, lambda s, csrf, body, remote: hmi.press(s, csrf, body.tag, remote, "http")))
        app.router.add_post("/api/ack", write_route(
            AckBody, lambda s, csrf, body, remote: hmi.acknowledge(s, csrf, body.alarm, remote, "http")))
        app.router.add_post("/api/programs/choose", write_route(
            ChooseBody, lambda s, csrf, body, remote: hmi.choose(s, csrf, body.id, remote, "http")))
        app.router.add_post("/api/programs/save", write_route(
            SaveBody, lambda s, csrf, body, remote: hmi.save_program(s, csrf, body.id, body.program, remote, "http")))
    app.router.add_static("/static", STATIC, show_index=False)

    async def lifecycle(app: web.Application):
        hmi.link.start()
        task = asyncio.create_task(hmi.push_loop())
        yield
        task.cancel()
        hmi.link.stop()
        hmi.close()

    async def close_sockets(app: web.Application):
        # before the server waits for open handlers, or an open page holds up the shutdown
        for ws in list(hmi.sockets):
            await ws.close(code=1001, message=b"server shutdown")

    app.cleanup_ctx.append(lifecycle)
    app.on_shutdown.append(close_sockets)
    return app


async def _on_message(hmi: HmiServer, ws: web.WebSocketResponse, request: web.Request, data: str) -> None:
    """A page's request over the websocket; every kind carries the session's CSRF token."""
    s = hmi.sessions.get(request.cookies.get(COOKIE))  # re-checked: the session may have ended
    remote = _remote(request)
    if not hmi.can_write:
        hmi.log_security("write ignored in lab mode", remote, user=s.user if s else None, message=data)
        return
    try:
        msg = parse(WsMessage, data)
    except BadRequest as exc:
        result = hmi.refuse(s, remote, "websocket", None, data, (exc.status, exc.message))
        await _answer(ws, {"type": "result", "id": None, **result})
        return
    if msg.type == "write":
        result = hmi.write(s, msg.csrf, msg.tag, msg.value, remote, "websocket")
    elif msg.type == "press":
        result = await hmi.press(s, msg.csrf, msg.tag, remote, "websocket")
    else:
        result = await hmi.acknowledge(s, msg.csrf, msg.alarm, remote, "websocket")
    await _answer(ws, {"type": "result", "id": msg.id, **result})


async def _answer(ws: web.WebSocketResponse, message: dict) -> None:
    """The result for the page that asked; a page gone meanwhile (a press waits seconds) gets none."""
    try:
        await ws.send_str(json.dumps(message, default=_jsonable))
    except (ConnectionError, RuntimeError):
        pass


# -- command line -------------------------------------------------------------------

def _port(text: str) -> int:
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a port number, got {text!r}") from None
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"expected a port number 0 … 65535, got {port}")
    return port


def _parser() -> argparse.ArgumentParser:
    from job.session import PLANTS

    p = argparse.ArgumentParser(prog="camdrum hmi", description="Serve the technician's HMI in the browser.")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default: localhost only)")
    p.add_argument("--port", type=_port, default=8080, help="TCP port (default 8080)")
    p.add_argument("--config", default="hmi_users.yaml", help="users file: names, roles, scrypt hashes")
    p.add_argument("--tags", default=None, help="tag table (default: the program's hmi_tags.yaml)")
    p.add_argument("--hmi-config", default=str(DEFAULT_HMI_CONFIG), help="alarms, trends, push buttons, limit pairs")
    p.add_argument("--texts", default=str(DEFAULT_TEXTS), help="the panel's texts, Swedish and English")
    p.add_argument("--state", default="camdrum-out/hmi",
                   help="folder for sessions, the audit and security logs and the alarm history")
    p.add_argument("--lab", action="store_true", help="read-only view for the lab: no write path at all")
    p.add_argument("--tls-cert", help="serve HTTPS with this certificate (PEM)")
    p.add_argument("--tls-key", help="and this private key (PEM)")
    p.add_argument("--drive", default="sim", help="'sim' (emulated drive and plant) or a serial port")
    p.add_argument("--profile", default="nfo-sinus", help="the drive's register profile (name or YAML path)")
    p.add_argument("--emulated-drive", action="store_true",
                   help="the drive on --drive is the emulator (`camdrum drive`): allow the profile's emulator_only fields")
    p.add_argument("--plant", default="suspension", metavar="{" + ",".join(PLANTS) + ",fmu:MODEL.fmu}",
                   help="what turns behind the emulated drive: the suspension-on-drum model (default), the stand-in, "
                        "or the drum with an FMI co-simulation FMU's suspension (docs/cosim.md)")
    p.add_argument("--fmu-map", metavar="MAP.yaml",
                   help="with --plant fmu:: the FMU's variables for the drum's inputs and its outputs (docs/cosim.md)")
    p.add_argument("--program", default="demo", help="test program loaded at start-up (name or YAML file)")
    p.add_argument("--trace", help="play back this trace read-only instead of running the PLC")
    p.add_argument("--add-user", metavar="NAME", help="add or replace a user in --config, then exit")
    p.add_argument("--role", choices=[r.value for r in Role], help="role of the user added")
    p.add_argument("--password-stdin", action="store_true", help="read the new password from stdin")
    comm_cli.add_arguments(p, lab=False)      # --lab above makes the doors read-only too
    return p


def _add_user(args) -> int:
    if not args.role:
        print("camdrum hmi: --add-user needs --role viewer|operator|engineer", file=sys.stderr)
        return 2
    if args.password_stdin:
        password = sys.stdin.readline().rstrip("\n")
    else:
        password = getpass.getpass(f"password for {args.add_user}: ")
        if password != getpass.getpass("again: "):
            print("camdrum hmi: the passwords differ", file=sys.stderr)
            return 2
    try:
        add_user(args.config, args.add_user, Role(args.role), password)
    except ValueError as exc:
        print(f"camdrum hmi: {exc}", file=sys.stderr)
        return 2
    print(f"{args.config}: {args.add_user} ({args.role})")
    return 0


def _link(args, tags_path: str | None) -> tuple[Any, HmiConfig, Texts]:
    """The PLC behind the HMI (a trace played back, or the program on a soft-PLC in real time),
    and the HMI's configuration and texts checked against its tags."""
    from plc.tags import TagTable
    from hmi.plc_link import SessionLink, TraceLink

    if args.trace:
        from hmi.replay import Replay
        replay = Replay.load(args.trace)
        tags = TagTable.load(tags_path) if tags_path else replay.tag_table()
        return (TraceLink(replay, list(tags)), *_check_config(args, {t.name for t in tags}))
    from job.session import DriveOptions, Wiring, build_session, make_plant
    from networks.program import tags_path as program_tags
    from networks.program_file import load_program

    program = load_program(args.program)
    tags = TagTable.load(tags_path or program_tags())
    checked = _check_config(args, {t.name for t in tags})    # before the model's tables take their seconds
    if args.drive == "sim" and args.plant == "suspension":
        print(f"camdrum hmi: preparing the suspension model for {program.name} (its speed tables; the first run "
              "after an install also compiles its numba kernels, about 20 s)...", flush=True)
    real = args.drive != "sim"
    if args.fmu_map and not args.plant.startswith("fmu:"):
        raise ValueError("--fmu-map goes with --plant fmu:MODEL.fmu")
    plant = make_plant(args.plant, fmu_map=args.fmu_map) if args.plant.startswith("fmu:") else args.plant
    session = build_session(program, plant=plant, wiring=Wiring.PORT if real else Wiring.PTY,
                            drive=DriveOptions(profile=args.profile, device=args.drive if real else None,
                                                emulated=args.emulated_drive), actions=[], tags=tags)
    return (SessionLink(session, list(session.cpu.tags)), *checked)


def _check_config(args, names: set[str]) -> tuple[HmiConfig, Texts]:
    return load_hmi_config(args.hmi_config, names), load_texts(args.texts, names)


def _ssl_context(args) -> ssl.SSLContext | None:
    if not (args.tls_cert or args.tls_key):
        return None
    if not (args.tls_cert and args.tls_key):
        raise ValueError("--tls-cert and --tls-key go together")
    ctx = ssl.create_default_context(ssl.Purpose.CLIENT_AUTH)
    ctx.minimum_version = ssl.TLSVersion.TLSv1_2
    try:
        ctx.load_cert_chain(args.tls_cert, args.tls_key)
    except OSError as exc:     # ssl's own words ("[SSL] PEM lib") name neither file
        why = "not a PEM certificate and its private key" if isinstance(exc, ssl.SSLError) else exc.strerror
        raise ValueError(f"--tls-cert {args.tls_cert}, --tls-key {args.tls_key}: {why}") from None
    return ctx


def main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    if args.add_user:
        return _add_user(args)
    try:
        users = UserStore.load(args.config)
        ctx = _ssl_context(args)
        link, config, texts = _link(args, args.tags)
    except (PLCError, OSError, ValueError, ssl.SSLError) as exc:
        print(f"camdrum hmi: {exc}", file=sys.stderr)
        return 2
    if not len(users):
        print(f"camdrum hmi: no users in {args.config}; nobody can log in. Add one with\n"
              f"  camdrum hmi --config {args.config} --add-user NAME --role operator", file=sys.stderr)
    if ctx is None and args.host not in ("127.0.0.1", "localhost", "::1"):
        print(f"camdrum hmi: warning: listening on {args.host} without TLS; passwords and session "
              f"cookies cross the network in clear (use --tls-cert and --tls-key)", file=sys.stderr)
    hmi = HmiServer(link, users, config, Path(args.state), lab=args.lab, tls=ctx is not None, texts=texts)
    if comm_cli.requested(args) and args.trace:
        print("camdrum hmi: --s7 and --opcua need the live PLC, not a --trace playback", file=sys.stderr)
        return 2
    try:   # the doors' writes go to the HMI's audit log
        servers = None if args.trace else comm_cli.start(args, link.session.cpu, audit=hmi.audit.append,
                                                         lab=args.lab, prog="camdrum hmi")
    except (PLCError, ValueError) as exc:
        print(f"camdrum hmi: {exc}", file=sys.stderr)
        return 2
    scheme = "https" if ctx else "http"
    ready = f"camdrum hmi: {scheme}://{args.host}:{args.port}/ ({'lab view, read-only' if args.lab else 'operator HMI'})"
    try:   # the address is said once the server listens (run_app calls `print` then), not before
        web.run_app(make_app(hmi), host=args.host, port=args.port, ssl_context=ctx,
                    print=lambda _started: print(ready, flush=True), shutdown_timeout=5)
    except OSError as exc:   # the address is taken, or not ours to listen on (the app's cleanup has run)
        print(f"camdrum hmi: cannot listen on {args.host}:{args.port}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    finally:
        if servers is not None:
            servers.stop()
    return 0
