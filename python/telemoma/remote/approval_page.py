"""The robot operator's approval page, served by `telemoma remote serve` (--approval-page).

It shows who controls the robot and the pending take-over requests (name, peer address, how long
they have waited), with Approve / Refuse buttons. It listens on loopback by default (or the address or
network interface named), over HTTPS/WSS with the remote server's certificate (plain HTTP with
--no-tls), and needs a token created at every start: the page URL carries it (`/?token=...`), and the
page's WebSocket (`/ws?token=...`) must come from the page's own origin. The token is never logged:
the full URL goes to a file only the user can read (and the terminal, when stdout is one).

Each button press is decided by desk.decide() on the remote server's loop, the code the ROS services
and the terminal use, and logged there with the page client's address; this page's own event loop
only awaits the outcome, so neither the control loop nor the operators' links wait on it.
"""

import asyncio
import json
import logging
import os
import secrets
import sys
from typing import Any, Callable, Dict, Optional, Tuple

from ..devices.web.access import is_loopback, resolve_host, token_ok
from ..devices.web.ratelimit import TokenBucket
from ..lifecycle import LoopThread
from . import desk
from .aio import peer_of

log = logging.getLogger("telemoma.remote")

STATIC_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "static")
ASSETS: Dict[str, Tuple[str, str]] = {  # no state in these: served without the token
    "/static/approval.js": ("approval.js", "text/javascript; charset=utf-8"),
    "/static/approval.css": ("approval.css", "text/css; charset=utf-8"),
}
PAGE = ("approval.html", "text/html; charset=utf-8")
URL_FILE = "approval-url.txt"
STATE_HZ = 4.0
MAX_COMMAND_BYTES = 1024
MAX_BUFFERED_BYTES = 64 * 1024


def parse_where(where: str) -> Optional[Tuple[str, int]]:
    """`[HOST:]PORT` (HOST: an address or a network interface; PORT 0: any free port) or `off` (None)."""
    if where.strip().lower() == "off":
        return None
    host, _, port = where.rpartition(":")
    try:
        p = int(port)
    except ValueError:
        raise ValueError(f"--approval-page {where}: expected [HOST:]PORT or off") from None
    if not 0 <= p <= 65535:
        raise ValueError(f"--approval-page {where}: port out of range")
    return resolve_host(host or "127.0.0.1"), p


class ApprovalPage:
    def __init__(self, server: Any, estopped: Callable[[], bool], host: str = "127.0.0.1", port: int = 0,
                 tls: bool = True, cert_dir: str = "", url_dir: str = "") -> None:
        self.server, self.estopped = server, estopped
        self.host, self.port, self.tls, self.cert_dir = host, port, tls, cert_dir
        self.url_file = os.path.join(url_dir, URL_FILE) if url_dir else ""
        self.token = secrets.token_urlsafe(18)  # a new one at every start, never logged
        self.clients = 0
        self.refused = 0
        self._kinds: Dict[Tuple[str, str], int] = {}
        self._aio = LoopThread("approval-page", log, "the approval page")

    @property
    def scheme(self) -> str:
        return "https" if self.tls else "http"

    @property
    def url(self) -> str:
        return f"{self.scheme}://{self.host}:{self.port}/?token={self.token}"

    def start(self) -> None:
        ctx = None
        if self.tls:
            from ..devices.web.certs import default_cert_dir, ensure_certificate, server_context

            ctx = server_context(*ensure_certificate(self.cert_dir or default_cert_dir()))
        error = self._aio.start(lambda: self._serve(ctx))
        if error:
            raise RuntimeError(error)
        where = f"{self.scheme}://{self.host}:{self.port}/"
        if self.url_file:
            try:
                fd = os.open(self.url_file, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
                with os.fdopen(fd, "w") as f:
                    os.fchmod(f.fileno(), 0o600)
                    f.write(self.url + "\n")
            except OSError as exc:
                log.warning("approval page: cannot write %s (%s)", self.url_file, exc)
        log.info("approval page at %s?token=... (the full URL is in %s)", where, self.url_file or "no file")
        if not self.tls and not is_loopback(self.host):
            log.warning("the approval page on %s has NO TLS: its token crosses the network in clear", self.host)
        try:
            if sys.stdout.isatty():
                print(f"approval page (take-over requests): {self.url}", flush=True)
        except (AttributeError, ValueError):
            pass

    def stop(self) -> None:
        self._aio.stop()

    async def _serve(self, ctx: Any) -> None:
        from websockets.asyncio.server import serve

        ws_log = logging.getLogger("telemoma.remote.approval.ws")
        if ws_log.level == logging.NOTSET:
            ws_log.setLevel(logging.ERROR)
        try:
            server = await serve(self._handle, self.host, self.port, ssl=ctx, process_request=self._http,
                                 max_size=MAX_COMMAND_BYTES, max_queue=4, logger=ws_log, compression=None)
        except OSError as exc:
            self._aio.ready(f"cannot serve the approval page on {self.host}:{self.port}: {exc.strerror or exc}")
            return
        self.port = server.sockets[0].getsockname()[1] if server.sockets else self.port
        self._aio.ready()
        await self._aio.stopped()
        server.close()
        await server.wait_closed()

    # ------------------------------------------------------------------ HTTP: the page and its assets
    def _forbid(self, connection: Any, why: str) -> Any:
        """403, logged with the peer: the first 3 per address and reason, then every 100th (a flood)."""
        self.refused += 1
        peer = peer_of(connection)
        key = (peer.rsplit(":", 1)[0], why)
        kinds = self._kinds = self._kinds if len(self._kinds) < 1024 else {}  # bounded
        k = kinds[key] = kinds.get(key, 0) + 1
        if k <= 3 or k % 100 == 0:
            log.warning("approval page: refused %s: %s (%d refusals)", peer, why, self.refused)
        return connection.respond(403, "forbidden: open the URL that remote serve wrote\n")

    def _http(self, connection: Any, request: Any) -> Any:
        from websockets.datastructures import Headers
        from websockets.http11 import Response

        path, _, query = request.path.partition("?")
        given = next((v[6:] for v in query.split("&") if v.startswith("token=")), "")
        if path == "/ws":
            origin = request.headers.get("Origin")
            if not token_ok(self.token, given):
                return self._forbid(connection, "WebSocket with a missing or wrong token")
            if origin and origin != f"{self.scheme}://{request.headers.get('Host', '')}":
                return self._forbid(connection, f"WebSocket from a foreign page ({origin[:100]})")
            return None
        headers = Headers()
        headers["Cache-Control"] = "no-store"
        headers["X-Content-Type-Options"] = "nosniff"
        headers["Referrer-Policy"] = "no-referrer"  # the page URL carries the token
        if path == "/":
            if not token_ok(self.token, given):
                return self._forbid(connection, "page request with a missing or wrong token")
            page = PAGE
        elif path in ASSETS:
            page = ASSETS[path]
        else:
            return Response(404, "Not Found", headers, b"not found\n")
        with open(os.path.join(STATIC_DIR, page[0]), "rb") as f:
            body = f.read()
        headers["Content-Type"] = page[1]
        headers["Content-Security-Policy"] = "default-src 'self'; connect-src 'self'; frame-ancestors 'none'"
        return Response(200, "OK", headers, body)

    # ------------------------------------------------------------------ WebSocket: state and decisions
    async def _handle(self, ws: Any) -> None:
        peer = peer_of(ws)
        self.clients += 1
        log.info("approval page opened from %s", peer)
        pusher = asyncio.ensure_future(self._push(ws))
        bucket = TokenBucket(5.0, 10.0)
        try:
            async for raw in ws:
                if not bucket.allow():
                    continue  # a stuck key or a script: the excess is dropped
                await ws.send(json.dumps(await self._command(raw, peer)))
        except Exception:  # the page closed
            pass
        finally:
            pusher.cancel()
            self.clients -= 1
            log.info("approval page from %s closed", peer)

    async def _command(self, raw: Any, peer: str) -> Dict[str, Any]:
        try:
            msg = json.loads(raw)
            verb, number = msg["type"], msg.get("number")
            if verb not in desk.VERBS or not (number is None or (isinstance(number, int)
                                                                 and not isinstance(number, bool))):
                raise ValueError
        except (ValueError, TypeError, KeyError, AttributeError):
            return {"type": "result", "ok": False, "message": "expected {type: approve|refuse, number: N}"}
        ok, text = await self._on_server(lambda: desk.decide(self.server, verb, number, f"approval page {peer}"))
        return {"type": "result", "ok": ok, "message": text, "verb": verb, "number": number}

    async def _on_server(self, fn: Callable[[], Any]) -> Any:
        fut = self.server.submit(fn)
        if fut is None:
            return False, "the remote server is not running"
        try:
            return await asyncio.wait_for(asyncio.wrap_future(fut), desk.DECISION_TIMEOUT_S)
        except asyncio.TimeoutError:
            return False, "no answer from the remote server"

    async def _push(self, ws: Any) -> None:
        transport = getattr(ws, "transport", None)
        while True:
            snap = await self._on_server(lambda: desk.snapshot(self.server, self.estopped()))
            if isinstance(snap, dict) and not (transport is not None
                                               and transport.get_write_buffer_size() > MAX_BUFFERED_BYTES):
                snap["type"] = "state"
                await ws.send(json.dumps(snap))
            await asyncio.sleep(1.0 / STATE_HZ)
