"""`camdrum replay TRACE`: the training replay in the browser.

The server holds the trace (`hmi.replay.Replay`, either format) and answers read-only
questions: a step's view, the next or previous step, a seek by time or record, the
next breakpoint, the why-walk. The page keeps the cursor, a position (record, network).
There is no PLC link and no route that changes anything, so a replay cannot reach a
live PLC.
"""
from __future__ import annotations

import argparse
import gc
import json
import sys
from pathlib import Path

from aiohttp import web

from hmi.ladder_view import ReplayLadder
from hmi.replay import Breakpoint, Replay
from hmi.server import SECURITY_HEADERS, STATIC
from plc.errors import ReplayError

REPLAY_KEY: web.AppKey[Replay] = web.AppKey("replay", Replay)


def _int(request: web.Request, name: str, default: int | None = None) -> int:
    raw = request.query.get(name)
    if raw is None and default is not None:
        return default
    try:
        return int(raw)
    except (TypeError, ValueError):
        # JSON like every other answer, so the page can show it (an empty scan box, say)
        raise web.HTTPBadRequest(text=json.dumps({"error": f"{name}: expected a whole number, got {raw!r}"}),
                                 content_type="application/json") from None


def _breakpoint(replay: Replay, text: str) -> Breakpoint:
    """`text` as a breakpoint that can hit in this trace: a network it has, a tag of its tag table."""
    bp = Breakpoint.parse(text)
    numbers = [n for n, _ in replay.header.get("networks", [])]
    if bp.network is not None and numbers and bp.network not in numbers:
        raise ValueError(f"breakpoint: this trace has no network {bp.network} (networks {numbers[0]}–{numbers[-1]})")
    tag = bp.condition.tag if bp.condition is not None else None
    if tag is not None and replay.tags is not None and not tag.startswith("%") and tag not in replay.tags:
        raise ValueError(f"breakpoint: no tag {tag!r} in the trace's tag table ({replay.tags.file})")
    return bp


def make_replay_app(replay: Replay, name: str = "trace", program=None) -> web.Application:
    """The replay's routes; `program` (its networks' ladder declarations) adds the LAD view with status."""
    @web.middleware
    async def headers(request, handler):
        try:
            resp = await handler(request)
        except ReplayError as exc:              # a damaged frame met on the way: say which
            resp = web.json_response({"error": str(exc)}, status=500)
        resp.headers.update(SECURITY_HEADERS)
        return resp

    app = web.Application(middlewares=[headers])
    app[REPLAY_KEY] = replay

    def pos_of(request) -> tuple[int, int]:
        """The position in the query (``r``: record, ``k``: network in it), checked against the trace."""
        first = replay.first_step()
        ri = _int(request, "r", first[0])
        k = _int(request, "k", -1 if "r" in request.query else first[1])
        if not replay.first_record <= ri < replay.end_record:
            raise web.HTTPBadRequest(text=f"r: expected a record {replay.first_record} … "
                                          f"{replay.end_record - 1}, got {ri}")
        return ri, k

    async def page(request):
        return web.FileResponse(STATIC / "replay.html")

    async def info(request):
        return web.json_response({"name": name, "first_record": replay.first_record,
                                  "end_record": replay.end_record, "frames": replay.frames,
                                  "t0_ns": replay.t0_ns, "t1_ns": replay.t1_ns, "first": replay.first_step(),
                                  "networks": replay.header.get("networks", []), "tags": replay.tag_names()})

    async def view(request):
        return web.json_response(replay.view(pos_of(request)))

    async def step(request):
        return web.json_response({"pos": replay.move(replay.clamp(pos_of(request)), _int(request, "dir", 1))})

    async def scan(request):
        return web.json_response({"pos": replay.next_scan(replay.clamp(pos_of(request)), _int(request, "dir", 1))})

    async def seek(request):
        if "t" in request.query:                    # milliseconds since the first record
            return web.json_response({"pos": replay.seek_time(replay.t0_ns + _int(request, "t") * 1_000_000)})
        if "scan" in request.query:
            try:
                return web.json_response({"pos": replay.seek_scan(_int(request, "scan"))})
            except ReplayError as exc:
                return web.json_response({"error": str(exc)}, status=404)
        return web.json_response({"pos": replay.seek_record(_int(request, "record"))})

    async def run(request):
        try:
            bps = [_breakpoint(replay, b) for b in request.query.getall("bp", [])]
        except ValueError as exc:
            return web.json_response({"error": str(exc)}, status=400)
        found = replay.run_to(replay.clamp(pos_of(request)), bps)    # time-boxed: see Replay.run_to
        return web.json_response({"pos": found.pos, "hit": str(found.hit) if found.hit else None,
                                  "complete": found.complete})

    async def check_bp(request):
        try:
            return web.json_response({"ok": True, "text": str(_breakpoint(replay, request.query.get("bp", "")))})
        except ValueError as exc:
            return web.json_response({"ok": False, "error": str(exc)}, status=400)

    async def why(request):
        tag = request.query.get("tag", "")
        node = replay.why(tag, replay.clamp(pos_of(request)))
        if node is None:
            return web.json_response({"error": f"{tag!r} has not changed up to this step"}, status=404)
        return web.json_response(node)

    ladder = ReplayLadder(replay, program) if program is not None else None

    async def lad(request):
        if ladder is None:
            return web.json_response({"error": "no program to draw the networks from"}, status=404)
        return web.json_response(ladder.view(pos_of(request), request.query.get("why") or None))

    app.router.add_get("/", page)
    app.router.add_get("/api/lad", lad)
    app.router.add_get("/api/info", info)
    app.router.add_get("/api/view", view)
    app.router.add_get("/api/step", step)
    app.router.add_get("/api/scan", scan)
    app.router.add_get("/api/seek", seek)
    app.router.add_get("/api/run", run)
    app.router.add_get("/api/breakpoint", check_bp)
    app.router.add_get("/api/why", why)
    app.router.add_static("/static", STATIC, show_index=False)
    return app


def _program(profile: str):
    """The bench program's declarations, for drawing (its port goes nowhere); None for an unknown profile."""
    from networks.program import program_factory
    from rig.yamlconfig import ConfigError

    try:
        return program_factory("demo", profile)()
    except (ConfigError, OSError, ValueError):
        return None


def main(argv: list[str]) -> int:
    from plc.errors import PLCError

    p = argparse.ArgumentParser(prog="camdrum replay", description="Step a recorded trace in the browser.")
    p.add_argument("trace", help="trace written by `camdrum run`: a compact trace directory or a .jsonl file")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default: localhost only)")
    p.add_argument("--port", type=int, default=8081)
    p.add_argument("--profile", default="nfo-sinus",
                   help="drive profile the run used: the LAD view draws its registers (default nfo-sinus)")
    args = p.parse_args(argv)
    try:
        replay = Replay.load(args.trace)
    except (PLCError, OSError) as exc:
        print(f"camdrum replay: {exc}", file=sys.stderr)
        return 2
    program = _program(args.profile)
    if program is None:
        print(f"camdrum replay: --profile {args.profile}: not a drive profile (a shipped name or a YAML file)",
              file=sys.stderr)
        return 2
    if replay.first_step() is None:
        print(f"camdrum replay: {args.trace}: no network ran in this trace", file=sys.stderr)
        return 2
    # Everything loaded so far lives as long as the process: frozen, the collector's full
    # passes skip it, which keeps them short while seeks build and drop windows.
    gc.freeze()
    span = (replay.t1_ns - replay.t0_ns) / 1e9
    print(f"camdrum replay: http://{args.host}:{args.port}/ (records {replay.first_record} … "
          f"{replay.end_record - 1}, {span:.1f} s)", flush=True)
    web.run_app(make_replay_app(replay, Path(args.trace).name, program), host=args.host, port=args.port,
                print=None)
    return 0
