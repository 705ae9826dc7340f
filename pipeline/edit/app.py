"""The editor's web app: Starlette routes in front of an :class:`~pipeline.edit.session.EditSession`, and its guards.

Every request passes :class:`Guard` first:

- ``Host`` must be one of the server's own names (``127.0.0.1:PORT``,
  ``localhost:PORT``, or the address given with ``--host``): a page of
  another site that rebinds its DNS name to 127.0.0.1 reaches the server
  with its own name as ``Host`` and is refused (400).
- ``Origin``, when sent, must be ``http://`` plus one of those names (403).
- The random token printed in the URL must come with every request: as
  ``?token=``, as the ``X-Arlayout-Token`` header, or (for ``GET``, after the
  page was loaded once) as the ``SameSite=Strict`` cookie the page sets
  (403). A ``POST`` needs the header or the query.
- Bodies are JSON objects of at most :data:`MAX_BODY_BYTES` (413), their
  fields checked like a furniture list's (400 naming the field, the scene
  unchanged); an edit that cannot be done is a 409 with the reason.

Routes: ``GET /`` (the page), ``GET /static/NAME`` (its CSS and JavaScript,
from this package only), ``GET /api/state``, ``GET /api/preview.jpg``,
``GET /files/NAME`` (a file of the run's folder, never outside it),
``POST /api/drop`` ``{"id", "xy_m": [x, y], "yaw_rad"}``, ``/api/delete``
``{"id"}``, ``/api/add`` ``{"class"}``, ``/api/undo``, ``/api/redo``,
``/api/save`` (``{}``).

The session is used from one worker thread only (it holds the renderer's
OpenGL context, and edits come one at a time).
"""

from __future__ import annotations

import asyncio
import contextlib
import hmac
import json
import logging
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from pipeline.errors import ArlayoutError

log = logging.getLogger("arlayout.edit")

__all__ = ["create_app", "MAX_BODY_BYTES", "TOKEN_HEADER", "TOKEN_COOKIE", "STATIC_DIR"]

MAX_BODY_BYTES = 16 * 1024
"""Largest request body accepted, bytes (an edit is a few dozen)."""
TOKEN_HEADER = "x-arlayout-token"
TOKEN_COOKIE = "arlayout_token"
STATIC_DIR = Path(__file__).resolve().parent / "static"
STATIC_FILES = {"editor.js": "text/javascript; charset=utf-8", "editor.css": "text/css; charset=utf-8"}
SECURITY_HEADERS = {
    "x-content-type-options": "nosniff",
    "referrer-policy": "no-referrer",  # the token is in the URL
    "cache-control": "no-store",
    "x-frame-options": "DENY",
    "content-security-policy": "default-src 'self'; img-src 'self' blob: data:; style-src 'self'; script-src 'self'; "
                               "connect-src 'self'; frame-ancestors 'none'; base-uri 'none'; form-action 'none'",
}


class BadRequest(ArlayoutError):
    """A request body that is not what the route takes; the message names the field."""


def _error(status: int, message: str):
    from starlette.responses import JSONResponse

    return JSONResponse({"error": message}, status_code=status, headers=SECURITY_HEADERS)


class Guard:
    """ASGI middleware refusing requests with a foreign ``Host`` or ``Origin``, without the token, or too large.

    Parameters
    ----------
    app : ASGI app
    token : str
    allowed_hosts : iterable of str
        ``Host`` header values that name this server (``"127.0.0.1:8765"``).
    """

    def __init__(self, app, token: str, allowed_hosts):
        self.app = app
        self.token = token
        self.hosts = {h.lower() for h in allowed_hosts}
        self.origins = {f"http://{h}" for h in self.hosts}

    def _refusal(self, scope) -> tuple[int, str] | None:
        from http.cookies import SimpleCookie
        from urllib.parse import parse_qs

        headers: dict[str, list[str]] = {}
        for k, v in scope.get("headers", []):
            headers.setdefault(k.decode("latin-1").lower(), []).append(v.decode("latin-1"))
        host = headers.get("host", [""])
        if len(host) != 1 or host[0].lower() not in self.hosts:
            return 400, f"refused: Host {host[0] if host else '(none)'!r} is not this editor's address"
        origin = headers.get("origin")
        if origin is not None and (len(origin) != 1 or origin[0].lower() not in self.origins):
            return 403, f"refused: a request from {origin[0]!r}, which is not this editor's page"
        if headers.get("sec-fetch-site", ["same-origin"])[0] not in ("same-origin", "none"):
            return 403, "refused: a cross-site request"
        length = headers.get("content-length", ["0"])[0]
        if not length.isdigit():
            return 400, "refused: a Content-Length that is not a number"
        if int(length) > MAX_BODY_BYTES:
            return 413, f"refused: a body of {length} bytes; the editor takes at most {MAX_BODY_BYTES}"
        given = parse_qs(scope.get("query_string", b"").decode("latin-1")).get("token", [])
        given += headers.get(TOKEN_HEADER, [])
        if scope.get("method", "GET") in ("GET", "HEAD"):
            for c in headers.get("cookie", []):
                try:
                    jar = SimpleCookie(c)
                except Exception:  # a malformed cookie header is no token
                    continue
                if TOKEN_COOKIE in jar:
                    given.append(jar[TOKEN_COOKIE].value)
        if not any(hmac.compare_digest(g.encode("utf-8", "replace"), self.token.encode()) for g in given):
            return 403, "refused: no valid token; open the URL that `arlayout edit` printed"
        return None

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            if scope["type"] == "websocket":
                await send({"type": "websocket.close", "code": 1008})
                return
            await self.app(scope, receive, send)
            return
        refused = self._refusal(scope)
        if refused is not None:
            await _error(*refused)(scope, receive, send)
            return
        await self.app(scope, receive, send)


async def _json_body(request) -> dict:
    """The request's JSON object, read with the size limit (chunked bodies included)."""
    body = b""
    async for chunk in request.stream():
        body += chunk
        if len(body) > MAX_BODY_BYTES:
            raise BadRequest(f"a body of more than {MAX_BODY_BYTES} bytes")
    if not body:
        return {}
    try:
        data = json.loads(body.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise BadRequest(f"the body is not JSON ({e})") from None
    if not isinstance(data, dict):
        raise BadRequest(f"the body must be a JSON object, got {type(data).__name__}")
    return data


def _fields(data: dict, required: tuple, optional: tuple = ()) -> dict:
    unknown = sorted(set(data) - set(required) - set(optional))
    if unknown:
        raise BadRequest(f"unknown field(s) {', '.join(map(repr, unknown))}; this request takes "
                         + (", ".join(required + optional) or "no fields"))
    missing = [k for k in required if k not in data]
    if missing:
        raise BadRequest(f"missing field(s) {', '.join(missing)}")
    return data


def create_app(session, *, token: str, allowed_hosts, on_ready=None):
    """The editor's ASGI app for ``session``.

    Parameters
    ----------
    session : EditSession
    token : str
        The secret every request must carry.
    allowed_hosts : iterable of str
        ``Host`` values of this server (see :class:`Guard`).
    on_ready : callable, optional
        Called once the first preview is rendered, before the first request is served.
    """
    from starlette.applications import Starlette
    from starlette.responses import FileResponse, HTMLResponse, JSONResponse, Response
    from starlette.routing import Route

    from pipeline.edit.session import EditRefused

    worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="arlayout-edit")

    async def in_worker(fn, *args):
        return await asyncio.get_running_loop().run_in_executor(worker, fn, *args)

    def state_response(extra=None):
        d = session.to_dict()
        if extra:
            d.update(extra)
        return JSONResponse(d, headers=SECURITY_HEADERS)

    async def page(request):
        html = (STATIC_DIR / "index.html").read_text(encoding="utf-8")
        resp = HTMLResponse(html, headers=SECURITY_HEADERS)
        resp.set_cookie(TOKEN_COOKIE, token, httponly=True, samesite="strict", path="/")
        return resp

    async def static(request):
        name = request.path_params["name"]
        if name not in STATIC_FILES:
            return _error(404, f"no static file {name!r}")
        return FileResponse(STATIC_DIR / name, media_type=STATIC_FILES[name], headers=SECURITY_HEADERS)

    async def state(request):
        return await in_worker(state_response)

    async def preview(request):
        data = await in_worker(session.preview_jpeg)
        return Response(data, media_type="image/jpeg", headers=SECURITY_HEADERS)

    async def files(request):
        try:
            p = session.file_path(request.path_params["name"])
        except EditRefused as e:
            return _error(404, str(e))
        return FileResponse(p, headers=SECURITY_HEADERS)

    def action(fn):
        """A POST route: body checked by ``fn(session, body) -> extra`` in the worker; errors become 4xx."""

        async def route(request):
            try:
                body = await _json_body(request)
                extra = await in_worker(lambda: fn(body))
            except (BadRequest, ValueError, TypeError) as e:
                return _error(400, str(e))
            except EditRefused as e:
                return _error(409, str(e))
            except ArlayoutError as e:
                return _error(422, f"{type(e).__name__}: {e}")
            return await in_worker(state_response, extra)

        return route

    routes = [
        Route("/", page, methods=["GET"]),
        Route("/static/{name}", static, methods=["GET"]),
        Route("/favicon.ico", lambda request: Response(status_code=204, headers=SECURITY_HEADERS), methods=["GET"]),
        Route("/api/state", state, methods=["GET"]),
        Route("/api/preview.jpg", preview, methods=["GET"]),
        Route("/files/{name:path}", files, methods=["GET"]),
    ] + [Route(f"/api/{name}", action(fn), methods=["POST"]) for name, fn in _edit_actions(session).items()]

    async def not_found(request, exc):
        return _error(getattr(exc, "status_code", 404), getattr(exc, "detail", None) or "not found")

    async def server_error(request, exc):  # never a traceback to the page; the log has it
        log.exception("editor request failed: %s", request.url.path)
        return _error(500, f"internal error: {type(exc).__name__}")

    from starlette.exceptions import HTTPException

    @contextlib.asynccontextmanager
    async def lifespan(app):
        await in_worker(session.preview_jpeg)  # the worker's renderer made, the first preview ready
        if on_ready is not None:
            on_ready()
        yield
        worker.shutdown(wait=False)

    app = Starlette(routes=routes, exception_handlers={HTTPException: not_found, Exception: server_error},
                    lifespan=lifespan)
    app.state.session = session
    return Guard(app, token, allowed_hosts)


def _edit_actions(session) -> dict:
    """The editor's POST actions, ``name -> fn(body) -> extra``: each checks its body, then edits ``session``."""
    from pipeline.edit.session import check_id, check_pose

    def drop(body):
        _fields(body, ("id", "xy_m", "yaw_rad"))
        xy, yaw = check_pose(body["xy_m"], body["yaw_rad"])
        return {"moved": session.drop(check_id(body["id"]), xy, yaw)}

    def delete(body):
        _fields(body, ("id",))
        return {"removed": session.delete(check_id(body["id"]))}

    def add(body):
        _fields(body, ("class",))
        cls = body["class"]
        if not isinstance(cls, str) or not 0 < len(cls) <= 64:
            raise BadRequest(f"`class` must be a catalogue class name, got {cls!r}")
        return {"added": session.add(cls)}

    def undo(body):
        _fields(body, ())
        return {"done": session.undo()}

    def redo(body):
        _fields(body, ())
        return {"done": session.redo()}

    def save(body):
        _fields(body, ())
        return {"save": session.save()}

    return {"drop": drop, "delete": delete, "add": add, "undo": undo, "redo": redo, "save": save}
