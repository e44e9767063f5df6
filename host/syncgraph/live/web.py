"""The browser view: one page on 127.0.0.1 and a Server-Sent Events stream of snapshots.

Standard library only. ``GET /`` is the page (``page.html`` beside this file: inline
script and SVG, nothing fetched from elsewhere), ``GET /events`` streams each new
:meth:`LiveState.snapshot` as one ``data:`` line of JSON, ``GET /state`` answers the
latest snapshot once. The server binds the loopback address only, and answers only
requests addressed to it by that name (or localhost): the view shows a collective's
state and takes no commands, but it is nobody else's business.

A slow browser skips snapshots rather than queueing them: every event carries the
whole state, including the recent r(t), so the newest one is all a page needs.
"""

from __future__ import annotations

import json
import math
import threading
import time
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any, Callable

from syncgraph.errors import SyncgraphError
from syncgraph.live.state import LiveState

LOOPBACK = "127.0.0.1"
KEEPALIVE_S = 10.0
"""An SSE comment is sent after this long without a snapshot, so a closed page is noticed."""


def page_html() -> bytes:
    """The page, read from the package."""
    return resources.files("syncgraph.live").joinpath("page.html").read_bytes()


class _Stream:
    """The latest snapshot and its number; SSE handlers wait here for the next one."""

    def __init__(self) -> None:
        self.cond = threading.Condition()
        self.seq = 0
        self.data = b"{}"
        self.closed = False
        self.sent = 0
        """Snapshots written to event streams, all pages together."""
        self.clients = 0
        """Event streams open now."""

    def publish(self, data: bytes) -> None:
        with self.cond:
            self.data = data
            self.seq += 1
            self.cond.notify_all()

    def close(self) -> None:
        with self.cond:
            self.closed = True
            self.cond.notify_all()


class WebView:
    """Serve the live page on ``http://127.0.0.1:PORT/`` (port 0: any free port).

    Pass :meth:`update` to the feeders; it publishes a snapshot at most ``max_rate_hz``
    times a second (and always the state of a finished replay). Use as a context manager.

    Raises:
        SyncgraphError: the port cannot be bound (in use, or not allowed).
    """

    def __init__(self, port: int = 0, max_rate_hz: float = 30.0, clock: Callable[[], float] = time.monotonic) -> None:
        self.stream = _Stream()
        self.page = page_html()
        self.min_interval_s = 1.0 / max_rate_hz if max_rate_hz > 0 else 0.0
        self.clock = clock
        self.published = 0
        self._first = self._last = -math.inf
        self._pending: LiveState | None = None
        try:
            self.server = ThreadingHTTPServer((LOOPBACK, port), _handler(self))
        except OSError as e:
            raise SyncgraphError(f"cannot serve the live view on {LOOPBACK}:{port}: {e.strerror or e}") from None
        self.server.daemon_threads = True
        self._thread = threading.Thread(target=self.server.serve_forever, name="syncgraph-live-web", daemon=True)

    @property
    def url(self) -> str:
        host, port = self.server.server_address[:2]
        return f"http://{host}:{port}/"

    def start(self) -> "WebView":
        self._thread.start()
        return self

    def close(self) -> None:
        """Stop serving; open event streams end."""
        self.stream.close()
        self.server.shutdown()
        self.server.server_close()
        self._thread.join(timeout=5)

    def __enter__(self) -> "WebView":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def update(self, state: LiveState) -> None:
        """Publish ``state`` if the last snapshot is at least 1/max_rate_hz old (or the replay ended)."""
        now = self.clock()
        if state.finished or now - self._last >= self.min_interval_s:
            if not self.published:
                self._first = now
            self._last = now
            self.publish(state.snapshot())

    def publish(self, snapshot: dict[str, Any]) -> None:
        """Send ``snapshot`` to every open page."""
        self.stream.publish(json.dumps(snapshot, separators=(",", ":")).encode("utf-8"))
        self.published += 1

    @property
    def rate_hz(self) -> float | None:
        """Snapshots published per second between the first and the last one (None: fewer than two)."""
        span = self._last - self._first
        return (self.published - 1) / span if self.published > 1 and span > 0 else None


def _handler(view: WebView) -> type[BaseHTTPRequestHandler]:
    class Handler(BaseHTTPRequestHandler):
        server_version = "syncgraph-live"

        def log_message(self, format: str, *args: Any) -> None:  # noqa: A002  (the base class's name)
            return  # a request log would scroll the terminal dashboard away

        def do_GET(self) -> None:  # noqa: N802  (http.server's naming)
            path = self.path.split("?", 1)[0]
            port = view.server.server_address[1]
            if self.headers.get("Host", "") not in (f"{LOOPBACK}:{port}", f"localhost:{port}"):
                # A page from elsewhere that made its own name resolve to 127.0.0.1 (DNS rebinding)
                # would otherwise read the collective's state through the visitor's browser.
                self._send(HTTPStatus.FORBIDDEN, "text/plain; charset=utf-8",
                           f"the live view answers only to {LOOPBACK}:{port} and localhost:{port}\n".encode())
            elif path in ("/", "/index.html"):
                self._send(HTTPStatus.OK, "text/html; charset=utf-8", view.page)
            elif path == "/state":
                with view.stream.cond:
                    data = view.stream.data
                self._send(HTTPStatus.OK, "application/json", data)
            elif path == "/events":
                self._events()
            else:
                self._send(HTTPStatus.NOT_FOUND, "text/plain; charset=utf-8",
                           f"no such page: {path} (the live view is at /)\n".encode())

        def _send(self, status: HTTPStatus, kind: str, body: bytes) -> None:
            self.send_response(status)
            self.send_header("Content-Type", kind)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            self.wfile.write(body)

        def _events(self) -> None:
            self.send_response(HTTPStatus.OK)
            self.send_header("Content-Type", "text/event-stream")
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            stream, seen = view.stream, 0  # 0: nothing published yet, so wait for the first snapshot
            with stream.cond:
                stream.clients += 1
            try:
                while True:
                    with stream.cond:
                        stream.cond.wait_for(lambda: stream.closed or stream.seq != seen, timeout=KEEPALIVE_S)
                        if stream.closed:
                            return
                        fresh, seen, data = stream.seq != seen, stream.seq, stream.data
                    self.wfile.write(b"data: " + data + b"\n\n" if fresh else b": keepalive\n\n")
                    self.wfile.flush()
                    if fresh:
                        with stream.cond:
                            stream.sent += 1
            except (BrokenPipeError, ConnectionResetError):
                return  # the page was closed
            finally:
                with stream.cond:
                    stream.clients -= 1

    return Handler
