"""Serving the editor: a random token, a socket on 127.0.0.1 (or the ``--host`` given), uvicorn until Ctrl-C."""

from __future__ import annotations

import logging
import secrets
import socket

from pipeline.errors import ArlayoutError

log = logging.getLogger("arlayout.edit")

__all__ = ["EditorUnavailable", "LOCAL_HOSTS", "new_token", "bind", "allowed_hosts", "serve"]

#: Addresses that reach only this machine; any other ``--host`` gets a warning.
LOCAL_HOSTS = ("127.0.0.1", "localhost", "::1")


class EditorUnavailable(ArlayoutError):
    """The editor's optional dependencies are missing, or its address cannot be bound."""


def new_token() -> str:
    """A fresh secret for the URL (32 url-safe characters)."""
    return secrets.token_urlsafe(24)


def _require():
    try:
        import starlette  # noqa: F401
        import uvicorn  # noqa: F401
    except ImportError as e:
        raise EditorUnavailable(f"`arlayout edit` needs the editor's extra ({e.name} is missing): "
                                "pip install 'arlayout[edit]'") from None


def bind(host: str, port: int) -> socket.socket:
    """A listening TCP socket on ``host``:``port`` (0: a free port).

    Raises
    ------
    EditorUnavailable
        The address cannot be bound (in use, not this machine's).
    """
    try:
        info = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0]
        sock = socket.socket(info[0], socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(info[4])
    except OSError as e:
        raise EditorUnavailable(f"cannot listen on {host}:{port} ({e.strerror or e}); choose another --port or --host") from None
    sock.listen(64)
    return sock


def allowed_hosts(host: str, port: int) -> list[str]:
    """``Host`` header values that name the server at ``host``:``port``.

    >>> allowed_hosts("127.0.0.1", 8765)
    ['127.0.0.1:8765', 'localhost:8765', '[::1]:8765']
    """
    names = ["127.0.0.1", "localhost", "[::1]"] if host in LOCAL_HOSTS else [f"[{host}]" if ":" in host else host]
    return [f"{n}:{port}" for n in names]


def url_of(host: str, port: int, token: str) -> str:
    shown = "127.0.0.1" if host in LOCAL_HOSTS else (f"[{host}]" if ":" in host else host)
    return f"http://{shown}:{port}/?token={token}"


def serve(session, *, host: str = "127.0.0.1", port: int = 0, token: str | None = None, on_ready=None) -> None:
    """Serve ``session`` until Ctrl-C (or SIGTERM); returns when the server has stopped.

    Parameters
    ----------
    session : EditSession
    host, port : str, int
        Where to listen; port 0 picks a free one.
    token : str, optional
        Default a new random one.
    on_ready : callable, optional
        ``on_ready(url)`` once the server is ready to answer (the CLI prints the URL).
    """
    _require()
    import uvicorn

    from pipeline.edit.app import create_app

    token = token or new_token()
    sock = bind(host, port)
    port = sock.getsockname()[1]
    url = url_of(host, port, token)
    app = create_app(session, token=token, allowed_hosts=allowed_hosts(host, port),
                     on_ready=None if on_ready is None else lambda: on_ready(url))
    config = uvicorn.Config(app, log_level="warning", access_log=False, lifespan="on", timeout_graceful_shutdown=3)
    server = uvicorn.Server(config)
    try:
        server.run(sockets=[sock])
    except KeyboardInterrupt:  # uvicorn stops gracefully on Ctrl-C, then raises the signal again: that is our normal end
        pass
    finally:
        sock.close()
