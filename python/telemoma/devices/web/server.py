"""The HTTPS + WebSocket server behind the phone and Quest-browser devices.

One server per (host, port), shared by every device configured on that port: two phones (one per
arm) and a Quest can use one address. It serves the static pages from `static/` (a fixed list, no
file-system paths from the network) and a WebSocket at /ws speaking protocol.py:

0. a TCP connection is admitted only under the per-address and total caps (admission.py), before
   any TLS work; the TLS + WebSocket handshake must finish within `handshake_s`, the hello too;
1. the client's first message is `hello` (role phone|quest, arm left|right|auto, token, its clock);
   the server checks the token (constant-time; access.py: created at every start unless the config
   says `token: none`) and gives the connection to a free device (an arm, or the Quest) — or says why
   not and closes;
2. then pose / xr messages: size-bounded (the library closes a connection that sends more), rate
   limited per connection (the excess is dropped), validated; a message that fails validation
   disengages the device's arms and is answered with an error; seq must increase;
3. each message is stamped with its sender's time (clock.py); one older than the device's
   `max_age_s` when it is processed is dropped and disengages the device, so a backlog never drives;
4. a connection that goes silent for the device's `silence_s`, or closes, disengages its arms.

The server runs its own asyncio loop in a thread; devices get callbacks on that thread.
"""

import asyncio
import logging
import ssl
import threading
from typing import Any, ClassVar, Dict, List, Optional, Tuple

from ...channel.schema import now
from ...lifecycle import LoopThread
from ..base import DeviceError
from .access import announce, is_loopback, session_token, token_ok
from .admission import Admission, listen
from .certs import default_cert_dir, ensure_certificate, fingerprint, local_addresses, server_context
from .clock import SenderClock
from .endpoint import Endpoint, ServerSettings
from .pages import http_response
from .protocol import MAX_MESSAGE_BYTES, EpisodeButton, Hello, PhonePose, ProtocolError, XRFrame, parse_message, reply
from .ratelimit import TokenBucket

log = logging.getLogger("telemoma.web")

HELLO_TIMEOUT_S = 5.0
MAX_CONSECUTIVE_ERRORS = 50  # then the connection is closed: a client that only sends garbage
_LOG_EVERY = 100  # repeated per-connection problems are logged on the 1st and every 100th time


class _Claim:
    def __init__(self, peer: str) -> None:
        self.peer = peer
        self.last_rx = now()
        self.ws: Any = None


class WebServer:
    _shared: ClassVar[Dict[Tuple[str, int], "WebServer"]] = {}
    _shared_lock: ClassVar[threading.Lock] = threading.Lock()

    def __init__(self, settings: ServerSettings) -> None:
        self.settings = settings
        self.port = settings.port
        self._lock = threading.Lock()
        self._endpoints: List[Endpoint] = []
        self._claims: Dict[int, _Claim] = {}  # id(endpoint) -> connection holding it
        self._users = 0
        self._aio = LoopThread(f"web-{settings.port}", log, f"the teleop web server on port {settings.port}")
        self.cert_path = ""
        self.token = session_token(settings.token)  # never logged (access.announce shows it once)
        self.admission = Admission(settings.max_per_address, settings.max_connections)
        self.url_file = ""
        self.stats = {"connections": 0, "messages": 0, "rejected": 0, "rate_limited": 0, "late": 0}

    # ------------------------------------------------------------------ sharing between devices
    @classmethod
    def acquire(cls, settings: ServerSettings, endpoint: Endpoint) -> "WebServer":
        """The (started) server for these settings, shared by every device on the same port."""
        key = (settings.host, settings.port)
        with cls._shared_lock:
            srv = cls._shared.get(key) if settings.port else None
            if srv is not None and srv.settings != settings:
                raise DeviceError(f"devices sharing port {settings.port} must have the same host, cert_dir and "
                                  f"token params (or use different ports)")
            if srv is None:
                srv = cls(settings)
                srv._start()
                cls._shared[(settings.host, srv.port)] = srv
            srv._attach(endpoint)
            srv._users += 1
            return srv

    def release(self, endpoint: Endpoint) -> None:
        with self._shared_lock:
            self._detach(endpoint)
            self._users -= 1
            if self._users > 0:
                return
            self._shared.pop((self.settings.host, self.port), None)
        self._shutdown()

    def _attach(self, endpoint: Endpoint) -> None:
        with self._lock:
            for e in self._endpoints:
                if e.role == endpoint.role and e.side == endpoint.side:
                    raise DeviceError(f"two devices on port {self.port} both want the {endpoint.describe()} "
                                      f"connection; give one a different arm or port")
            self._endpoints.append(endpoint)

    def _detach(self, endpoint: Endpoint) -> None:
        with self._lock:
            if endpoint in self._endpoints:
                self._endpoints.remove(endpoint)
            claim = self._claims.pop(id(endpoint), None)
        if claim is not None and claim.ws is not None:
            self._aio.submit(claim.ws.close(1001, "device stopped"))

    def urls(self, path: str = "/", with_token: bool = False) -> List[str]:
        """The page's URLs on this machine (without the token unless asked: these are for logs)."""
        host = self.settings.host
        hosts = local_addresses() if host in ("0.0.0.0", "::") else [host]
        q = f"?token={self.token}" if (with_token and self.token) else ""
        return [f"https://{h}:{self.port}{path}{q}" for h in hosts]

    def how_to_open(self, path: str) -> str:
        """What a device logs: the URL without the token, and where the token is."""
        where = self.urls(path)[-1]
        if not self.token:
            return f"{where} (no token)"
        return f"{where}?token=... (the full URL is on the terminal and in {self.url_file})"

    # ------------------------------------------------------------------ lifecycle
    def _start(self) -> None:
        cert_dir = self.settings.cert_dir or default_cert_dir()
        try:
            self.cert_path, key_path = ensure_certificate(cert_dir)
        except OSError as exc:
            raise DeviceError(f"cannot create the page's TLS certificate in {cert_dir}: {exc}") from exc
        ctx = server_context(self.cert_path, key_path)
        error = self._aio.start(lambda: self._serve(ctx))
        if error:
            raise DeviceError(error)
        fp = fingerprint(self.cert_path)[:29] + "..."
        log.info("teleop page at %s (self-signed certificate SHA-256 %s: accept it once in the browser)",
                 " or ".join(self.urls()), fp)
        if not self.token:
            log.warning("the teleop page on %s:%d has NO token (params.token: none): anyone who can reach "
                        "this port can drive the robot", self.settings.host, self.port)
        if not is_loopback(self.settings.host):
            log.warning("the teleop page is served on %s:%d, reachable from the network (caps: %d connections, "
                        "%d per address)", self.settings.host, self.port, self.settings.max_connections,
                        self.settings.max_per_address)
        self.url_file = announce(self.urls("/phone") + self.urls("/quest"), self.token,
                                 self.settings.cert_dir or default_cert_dir(), fp)

    def _shutdown(self) -> None:
        self._aio.stop()

    async def _serve(self, ctx: ssl.SSLContext) -> None:
        try:
            from websockets.asyncio.server import serve
        except ImportError:
            self._aio.ready("the phone/Quest page needs the python package websockets >= 13 "
                            "(.venv/bin/pip install 'websockets>=13')")
            return
        ws_log = logging.getLogger("telemoma.web.ws")
        if ws_log.level == logging.NOTSET:  # the library logs every connection at INFO; ours already does
            ws_log.setLevel(logging.WARNING)
        try:
            sock = listen(self.settings.host, self.settings.port, self.admission)
        except OSError as exc:
            self._aio.ready(f"cannot serve the teleop page on {self.settings.host}:{self.settings.port}: "
                            f"{exc.strerror or exc} (another teleop running? set params.port, or params.host to "
                            f"an address of this machine)")
            return
        # bounded memory per connection: 8 KB messages, 4 queued, 16 KB of replies buffered
        server = await serve(self._handle, sock=sock, ssl=ctx, process_request=http_response,
                             max_size=MAX_MESSAGE_BYTES, max_queue=4, write_limit=16384,
                             open_timeout=self.settings.handshake_s, logger=ws_log)
        self.port = server.sockets[0].getsockname()[1] if server.sockets else self.port
        self._aio.ready()
        await self._aio.stopped()
        server.close()
        await server.wait_closed()

    # ------------------------------------------------------------------ WebSocket
    def _claim(self, hello: Hello, peer: str) -> Tuple[Optional[Endpoint], str]:
        """A free endpoint for this client, or (None, why not)."""
        with self._lock:
            cands = [e for e in self._endpoints if e.role == hello.role]
            if hello.role == "phone" and hello.arm != "auto":
                cands = [e for e in cands if e.side == hello.arm]
            if not cands:
                what = f"{hello.role} for the {hello.arm} arm" if hello.role == "phone" else hello.role
                have = ", ".join(e.describe() for e in self._endpoints) or "nothing"
                return None, f"this teleop session has no {what} (it takes: {have})"
            cands.sort(key=lambda e: e.side or "")
            t = now()
            for e in cands:
                held = self._claims.get(id(e))
                if held is None or t - held.last_rx > max(1.0, 3 * e.silence_s):
                    if held is not None and held.ws is not None:  # a dead phone must not block its arm
                        log.warning("%s: connection from %s went silent; %s takes over", e.describe(), held.peer,
                                    peer)
                        asyncio.ensure_future(held.ws.close(1008, "replaced by a new connection"))
                    self._claims[id(e)] = _Claim(peer)
                    return e, ""
            return None, ("already driven by another connected device "
                          f"({', '.join(self._claims[id(e)].peer for e in cands)})")

    async def _send(self, ws: Any, text: str) -> None:
        try:
            await ws.send(text)
        except Exception:  # the client is gone; its close is handled by the receive loop
            pass

    async def _refuse(self, ws: Any, peer: str, why: str) -> None:
        self.stats["rejected"] += 1
        address = peer.rsplit(":", 1)[0]
        if self.admission.should_log(address, "ws"):
            log.warning("refused WebSocket client %s: %s (%d refused so far; logged once a minute per address)",
                        peer, why, self.stats["rejected"])
        await self._send(ws, reply("error", message=why, fatal=True))
        await ws.close(1008, why[:120])

    async def _handle(self, ws: Any) -> None:
        from websockets.exceptions import ConnectionClosed

        peer = f"{ws.remote_address[0]}:{ws.remote_address[1]}" if ws.remote_address else "?"
        self.stats["connections"] += 1
        try:
            raw = await asyncio.wait_for(ws.recv(), HELLO_TIMEOUT_S)
            hello = parse_message(raw)
            if not isinstance(hello, Hello):
                raise ProtocolError("the first message must be a hello")
        except asyncio.TimeoutError:
            await self._refuse(ws, peer, f"no hello within {HELLO_TIMEOUT_S:.0f} s")
            return
        except ProtocolError as exc:
            await self._refuse(ws, peer, f"bad hello: {exc}")
            return
        except ConnectionClosed:
            return
        arrival = now()
        if not token_ok(self.token, hello.token):
            await self._refuse(ws, peer, "wrong or missing token (open the URL the teleop node showed on its "
                                         "terminal)")
            return
        endpoint, why = self._claim(hello, peer)
        if endpoint is None:
            await self._refuse(ws, peer, why)
            return
        claim = self._claims[id(endpoint)]
        claim.ws = ws
        log.info("%s connected from %s (%s)", endpoint.describe(), peer, hello.client or "unnamed client")
        await self._send(ws, reply("welcome", role=endpoint.role, arm=endpoint.side,
                                   max_rate_hz=endpoint.rate_hz, silence_ms=int(endpoint.silence_s * 1000)))
        clock = SenderClock()
        if hello.t is not None:
            clock.observe(hello.t, arrival)
        try:
            await self._receive(ws, endpoint, claim, peer, clock)
        except ConnectionClosed as exc:
            code = getattr(exc.rcvd, "code", None) or getattr(exc.sent, "code", None)
            if code == 1009:
                log.warning("%s (%s) sent a message larger than %d bytes: connection closed", endpoint.describe(),
                            peer, MAX_MESSAGE_BYTES)
        finally:
            endpoint.on_silent("disconnected", now())
            with self._lock:
                if self._claims.get(id(endpoint)) is claim:
                    del self._claims[id(endpoint)]
            log.info("%s disconnected (%s): its arm is disengaged", endpoint.describe(), peer)

    async def _receive(self, ws: Any, endpoint: Endpoint, claim: _Claim, peer: str, clock: SenderClock) -> None:
        bucket = TokenBucket(endpoint.rate_hz, endpoint.burst)
        last_seq = -1
        silent = late = False
        errors = consecutive = 0
        want: Tuple[type, ...] = (PhonePose,) if endpoint.role == "phone" else (XRFrame, EpisodeButton)
        name = endpoint.describe()
        while True:
            try:
                raw = await asyncio.wait_for(ws.recv(), endpoint.silence_s)
            except asyncio.TimeoutError:
                if not silent:
                    log.warning("%s (%s): no message for %.0f ms: disengaged until it sends again", name, peer,
                                endpoint.silence_s * 1000)
                    endpoint.on_silent("silent", now())
                    silent = True
                continue
            stamp = now()
            claim.last_rx = stamp
            if not bucket.allow():
                self.stats["rate_limited"] += 1
                if bucket.dropped % _LOG_EVERY == 1:
                    log.warning("%s (%s) sends faster than %.0f messages/s: dropping the excess (%d so far)", name,
                                peer, endpoint.rate_hz, bucket.dropped)
                continue
            try:
                msg = parse_message(raw)
                if not isinstance(msg, want):
                    raise ProtocolError(f"a {endpoint.role} connection sends {' or '.join(w.__name__ for w in want)} "
                                        f"messages, not {type(msg).__name__}")
                if msg.seq <= last_seq:
                    raise ProtocolError(f"seq {msg.seq} after {last_seq}: replayed or reordered message")
            except ProtocolError as exc:
                errors += 1
                consecutive += 1
                if errors % _LOG_EVERY == 1:
                    log.warning("%s (%s): invalid message (%s); arm disengaged (%d invalid so far)", name, peer, exc,
                                errors)
                endpoint.on_silent("invalid message", stamp)
                await self._send(ws, reply("error", message=str(exc)[:300]))
                if consecutive >= MAX_CONSECUTIVE_ERRORS:
                    await self._refuse(ws, peer, f"{consecutive} invalid messages in a row")
                    return
                continue
            consecutive = 0
            last_seq = msg.seq
            stamp, age = clock.observe(msg.t, stamp)
            age = max(age, now() - stamp)  # its age now: a stall while it was checked counts too
            if age > endpoint.max_age_s:  # a backlog (stall, flood): the operator has moved on since
                self.stats["late"] += 1
                if not late:
                    log.warning("%s (%s): messages arrive %.0f ms after they were sent (limit %.0f ms): dropped, "
                                "disengaged until they are fresh again", name, peer, age * 1000,
                                endpoint.max_age_s * 1000)
                    endpoint.on_silent("late messages", now())
                    late = True
                continue
            if late:
                log.info("%s (%s): messages are fresh again", name, peer)
                late = False
            if silent:
                log.info("%s (%s) is sending again", name, peer)
                silent = False
            self.stats["messages"] += 1
            try:
                endpoint.on_message(msg, stamp)
            except Exception:  # a device bug must not take the server down
                log.exception("%s failed to handle a message", name)
                endpoint.on_silent("device error", stamp)
