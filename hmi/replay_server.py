"""`camdrum replay TRACE.jsonl`: the training replay in the browser.

The server holds the trace (`hmi.replay.Replay`) and answers read-only questions: a
step's view, the next breakpoint, the why-walk. The page keeps the cursor. There is
no PLC link and no route that changes anything, so a replay cannot reach a live PLC.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from aiohttp import web

from hmi.replay import Breakpoint, Replay
from hmi.server import SECURITY_HEADERS, STATIC

REPLAY_KEY: web.AppKey[Replay] = web.AppKey("replay", Replay)


def _int(request: web.Request, name: str, default: int | None = None) -> int:
    raw = request.query.get(name)
    if raw is None and default is not None:
        return default
    try:
        return int(raw)
    except (TypeError, ValueError):
        raise web.HTTPBadRequest(text=f"{name}: expected an integer, got {raw!r}") from None


def make_replay_app(replay: Replay, name: str = "trace") -> web.Application:
    @web.middleware
    async def headers(request, handler):
        resp = await handler(request)
        resp.headers.update(SECURITY_HEADERS)
        return resp

    app = web.Application(middlewares=[headers])
    app[REPLAY_KEY] = replay
    last = len(replay.steps) - 1

    def step_of(request) -> int:
        step = _int(request, "step", 0)
        if not 0 <= step <= last:
            raise web.HTTPBadRequest(text=f"step: expected 0 … {last}, got {step}")
        return step

    async def page(request):
        return web.FileResponse(STATIC / "replay.html")

    async def info(request):
        names = sorted(t.name for t in replay.tags) if replay.tags is not None else sorted(replay.changes)
        return web.json_response({"name": name, "steps": len(replay.steps), "scans": len(replay.scans),
                                  "networks": replay.header.get("networks", []), "tags": names})

    async def view(request):
        return web.json_response(replay.view(step_of(request)))

    async def scan(request):
        return web.json_response({"step": replay.next_scan_step(step_of(request), _int(request, "dir", 1))})

    async def run(request):
        try:
            bps = [Breakpoint.parse(b) for b in request.query.getall("bp", [])]
        except ValueError as exc:
            return web.json_response({"error": str(exc)}, status=400)
        step, hit = replay.run_to(step_of(request), bps)
        return web.json_response({"step": step, "hit": str(hit) if hit else None})

    async def check_bp(request):
        try:
            return web.json_response({"ok": True, "text": str(Breakpoint.parse(request.query.get("bp", "")))})
        except ValueError as exc:
            return web.json_response({"ok": False, "error": str(exc)}, status=400)

    async def why(request):
        tag = request.query.get("tag", "")
        node = replay.why(tag, step_of(request))
        if node is None:
            return web.json_response({"error": f"{tag!r} has not changed up to this step"}, status=404)
        return web.json_response(node)

    app.router.add_get("/", page)
    app.router.add_get("/api/info", info)
    app.router.add_get("/api/view", view)
    app.router.add_get("/api/scan", scan)
    app.router.add_get("/api/run", run)
    app.router.add_get("/api/breakpoint", check_bp)
    app.router.add_get("/api/why", why)
    app.router.add_static("/static", STATIC, show_index=False)
    return app


def main(argv: list[str]) -> int:
    from plc.errors import PLCError

    p = argparse.ArgumentParser(prog="camdrum replay", description="Step a recorded trace in the browser.")
    p.add_argument("trace", help="trace file (JSON Lines) written by `camdrum run`")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default: localhost only)")
    p.add_argument("--port", type=int, default=8081)
    args = p.parse_args(argv)
    try:
        replay = Replay.load(args.trace)
    except (PLCError, OSError) as exc:
        print(f"camdrum replay: {exc}", file=sys.stderr)
        return 2
    if not replay.steps:
        print(f"camdrum replay: {args.trace}: no network ran in this trace", file=sys.stderr)
        return 2
    print(f"camdrum replay: http://{args.host}:{args.port}/ ({len(replay.scans)} scans, "
          f"{len(replay.steps)} network steps)", flush=True)
    web.run_app(make_replay_app(replay, Path(args.trace).name), host=args.host, port=args.port, print=None)
    return 0
