# Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
"""The viewer's HTTP server (aiohttp): a page and a small JSON/image API over one Session.

Security, in the order a request meets it:
  1. the socket is bound to 127.0.0.1 only;
  2. the Host header must name the loopback with our port (127.0.0.1, localhost, [::1]), so a
     page served from another origin cannot reach us through DNS rebinding;
  3. every request carries the random token (query `token=` or header `X-Idmatte-Token`),
     compared in constant time, so other local users and other pages cannot drive the session;
  4. bodies are at most MAX_BODY bytes, JSON objects with known keys and typed values;
  5. nothing in a request names a file: frames and layers are chosen by number and name from
     those given on the command line, static files from a fixed table, and saved files get a
     sanitised bare name inside --save-dir.
Refusals are 4xx with a one-line message; an unexpected error is a 500 and the server goes on.
"""

import asyncio
import hmac
import json
import os
import re
import secrets
from functools import partial
from pathlib import Path

from aiohttp import web

import idmatte

from . import encode
from .session import VIEWS, UsageError

STATIC = Path(__file__).with_name("static")
#: URL -> (file in static/, content type). The only files the server ever reads for the page.
STATIC_FILES = {
    "/": ("index.html", "text/html; charset=utf-8"),
    "/static/view.js": ("view.js", "text/javascript; charset=utf-8"),
    "/static/view.css": ("view.css", "text/css; charset=utf-8"),
}
MAX_BODY = 256 * 1024          # the longest matte list anyone pastes is far below this
MAX_LIST = 128 * 1024
MAX_QUERY = 1024               # a search box's text; a tree path is a name's beginning
MAX_ENTRIES = 64               # a tree node's entries (one per way its names spell it)
TOKEN_HEADER = "X-Idmatte-Token"
LOOPBACK_HOSTS = ("127.0.0.1", "localhost", "[::1]")
SAVE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,127}")
SAVE_KINDS = {"matte": ".exr", "graded": ".png"}

HEADERS = {
    # The page loads only from us: no CDN, no external request can even be attempted.
    "Content-Security-Policy": "default-src 'none'; script-src 'self'; style-src 'self'; "
                               "img-src 'self' blob:; connect-src 'self'; base-uri 'none'; "
                               "form-action 'none'; frame-ancestors 'none'",
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",   # the token is in the page's URL
    "Cache-Control": "no-store",
    "X-Frame-Options": "DENY",
}


def _refuse(status, message):
    return web.json_response({"error": message}, status=status, headers=HEADERS)


@web.middleware
async def _guard(request, handler):
    app = request.app
    allowed = {f"{h}:{app['bound']['port']}" for h in LOOPBACK_HOSTS}
    if request.headers.get("Host", "").lower() not in allowed:
        return _refuse(403, "Host header must name the loopback address with this port")
    token = request.headers.get(TOKEN_HEADER) or request.query.get("token", "")
    if not hmac.compare_digest(token.encode("utf-8", "replace"), app["token"].encode()):
        return _refuse(403, "missing or wrong token (use the URL the server printed)")
    try:
        response = await handler(request)
    except web.HTTPException as e:
        if e.status >= 400:
            return _refuse(e.status, e.reason)
        raise
    except (UsageError, idmatte.Error) as e:
        return _refuse(400, str(e))
    except Exception as e:  # the server must outlive any one request
        return _refuse(500, f"{type(e).__name__}: {e}")
    response.headers.update(HEADERS)
    return response


async def _run(request, fn, *args):
    """Runs a Session call in a worker thread: nodes release the GIL, the loop stays free."""
    return await asyncio.get_running_loop().run_in_executor(None, partial(fn, *args))


async def _json_body(request, keys):
    """The request's JSON object, with only `keys` allowed; raises UsageError."""
    if request.content_type != "application/json":
        raise UsageError("expected a JSON body (Content-Type: application/json)")
    try:
        body = json.loads(await request.read())
    except (ValueError, UnicodeDecodeError):
        raise UsageError("the body is not valid JSON") from None
    if not isinstance(body, dict):
        raise UsageError("expected a JSON object")
    unknown = sorted(set(body) - set(keys))
    if unknown:
        raise UsageError(f"unknown field {unknown[0]!r}")
    return body


def _int(value, what, low, high, query=False):
    """An int in [low, high]: from a query string's text when `query`, else a JSON number."""
    if query and isinstance(value, str):
        if not re.fullmatch(r"-?[0-9]{1,9}", value):
            raise UsageError(f"{what} must be an integer")
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise UsageError(f"{what} must be an integer in [{low}, {high}]")
    return value


def _short_text(value, what):
    """A query's text of at most MAX_QUERY characters (a search, a tree path), or UsageError."""
    if len(value) > MAX_QUERY:
        raise UsageError(f"{what} must be at most {MAX_QUERY} characters")
    return value


def _static(request):
    name, ctype = STATIC_FILES[request.path]
    text = (STATIC / name).read_bytes()
    if name == "index.html":
        # The page's own links carry the token (the token is URL-safe base64).
        text = text.replace(b"__TOKEN__", request.app["token"].encode())
    return web.Response(body=text, content_type=ctype.split(";")[0], charset="utf-8")


async def _state(request):
    state = await _run(request, request.app["session"].state)
    state["save_dir"] = request.app["save_dir"]
    return web.json_response(state)


async def _hover(request):
    x = _int(request.query.get("x"), "x", -(2**30), 2**30, query=True)
    y = _int(request.query.get("y"), "y", -(2**30), 2**30, query=True)
    ids = await _run(request, request.app["session"].hover, x, y)
    return web.json_response({"x": x, "y": y, "ids": ids})


async def _image(request):
    q = request.query
    view = q.get("view", "")
    if view not in VIEWS:
        raise UsageError(f"view must be one of {', '.join(VIEWS)}")
    width = _int(q.get("w", "0"), "w", 0, encode.MAX_WIDTH, query=True)
    fmt = q.get("format", "png")
    if fmt not in encode.FORMATS:
        raise UsageError(f"format must be one of {', '.join(encode.FORMATS)}")
    session = request.app["session"]

    def work():
        return encode.encode(session.image(view), width, fmt)

    data, mime = await _run(request, work)
    return web.Response(body=data, content_type=mime)


async def _pick(request):
    body = await _json_body(request, ("x", "y", "mode"))
    x = _int(body.get("x"), "x", -(2**30), 2**30)
    y = _int(body.get("y"), "y", -(2**30), 2**30)
    mode = body.get("mode", "add")
    if mode not in ("add", "remove"):
        raise UsageError("mode must be add or remove")
    await _run(request, request.app["session"].pick, x, y, mode == "remove")
    return await _state(request)   # the page needs the list and the new version at once


async def _list(request):
    body = await _json_body(request, ("list",))
    text = body.get("list")
    if not isinstance(text, str) or len(text) > MAX_LIST:
        raise UsageError(f"list must be a string of at most {MAX_LIST} characters")
    await _run(request, request.app["session"].set_list, text)
    return await _state(request)


async def _frame(request):
    body = await _json_body(request, ("frame",))
    frame = _int(body.get("frame"), "frame", -(2**31), 2**31 - 1)
    await _run(request, request.app["session"].set_frame, frame)
    return await _state(request)


async def _layer(request):
    body = await _json_body(request, ("layer",))
    name = body.get("layer")
    if not isinstance(name, str):
        raise UsageError("layer must be a string")
    await _run(request, request.app["session"].set_layer, name)
    return await _state(request)


async def _grade(request):
    body = await _json_body(request, ("grade", "before"))
    before = body.get("before", False)
    if not isinstance(before, bool):
        raise UsageError("before must be true or false")
    await _run(request, request.app["session"].set_grade, body.get("grade", {}), before)
    return await _state(request)


async def _tree(request):
    q = request.query
    path = _short_text(q.get("path", ""), "path")
    offset = _int(q.get("offset", "0"), "offset", 0, 2**31 - 1, query=True)
    return web.json_response(await _run(request, request.app["session"].tree_level, path, offset))


async def _names(request):
    query = _short_text(request.query.get("q", ""), "q")
    return web.json_response(await _run(request, request.app["session"].find_names, query))


async def _entries(request):
    body = await _json_body(request, ("entries", "mode"))
    entries = body.get("entries")
    if (not isinstance(entries, list) or not 0 < len(entries) <= MAX_ENTRIES
            or not all(isinstance(e, str) and 0 < len(e) <= MAX_QUERY for e in entries)):
        raise UsageError(f"entries must be a list of 1 to {MAX_ENTRIES} non-empty strings")
    mode = body.get("mode", "add")
    if mode not in ("add", "remove"):
        raise UsageError("mode must be add or remove")
    await _run(request, request.app["session"].edit_list, entries, mode == "remove")
    return await _state(request)


def save_path(save_dir, kind, name):
    """The file a save writes: a sanitised bare name inside save_dir, or UsageError."""
    if kind not in SAVE_KINDS:
        raise UsageError(f"kind must be one of {', '.join(SAVE_KINDS)}")
    ext = SAVE_KINDS[kind]
    if not isinstance(name, str) or not SAVE_NAME.fullmatch(name):
        raise UsageError("name must be a bare file name: letters, digits, '.', '_', '-'")
    if not name.lower().endswith(ext):
        name += ext
    if len(name) > 132 or ".." in name:
        raise UsageError("name must be a bare file name of at most 128 characters")
    path = os.path.join(save_dir, name)
    if os.path.islink(path) or (os.path.exists(path) and not os.path.isfile(path)):
        raise UsageError(f"{name}: exists in the save folder and is not a regular file")
    return path


async def _save(request):
    body = await _json_body(request, ("kind", "name"))
    kind = body.get("kind")
    path = save_path(request.app["save_dir"], kind, body.get("name"))
    session = request.app["session"]

    def work():
        if kind == "matte":
            session.save_matte(path)
        else:
            encode.write_png(session.graded_display_image(), path)

    await _run(request, work)
    return web.json_response({"path": path, "name": os.path.basename(path)})


def make_app(session, save_dir, token=None, port=0):
    """The aiohttp application for `session`; serve() records the port it is bound to."""
    app = web.Application(middlewares=[_guard], client_max_size=MAX_BODY)
    app["session"] = session
    app["save_dir"] = os.path.abspath(save_dir)
    app["token"] = token or secrets.token_urlsafe(24)
    app["bound"] = {"port": port}   # mutable: the port is known only once bound
    for url in STATIC_FILES:
        app.router.add_get(url, _static)
    app.router.add_get("/api/state", _state)
    app.router.add_get("/api/hover", _hover)
    app.router.add_get("/api/image", _image)
    app.router.add_post("/api/pick", _pick)
    app.router.add_post("/api/list", _list)
    app.router.add_post("/api/frame", _frame)
    app.router.add_post("/api/layer", _layer)
    app.router.add_post("/api/grade", _grade)
    app.router.add_get("/api/tree", _tree)
    app.router.add_get("/api/names", _names)
    app.router.add_post("/api/entries", _entries)
    app.router.add_post("/api/save", _save)
    return app


async def serve(app, port=0, on_ready=None):
    """Serves `app` on 127.0.0.1:port (0: any free port) until cancelled."""
    runner = web.AppRunner(app, access_log=None)
    await runner.setup()
    try:
        site = web.TCPSite(runner, "127.0.0.1", port)
        await site.start()
        app["bound"]["port"] = runner.addresses[0][1]
        if on_ready:
            on_ready(f"http://127.0.0.1:{app['bound']['port']}/?token={app['token']}")
        await asyncio.Event().wait()
    finally:
        await runner.cleanup()
