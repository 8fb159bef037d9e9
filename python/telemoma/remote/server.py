"""The robot side's WebSocket server: authenticates operators, feeds the channel, sends state back.

Its own asyncio loop runs in a thread; the control loop never waits on it. Per connection: a nonce challenge
answered with HMAC(token) within HELLO_TIMEOUT_S; then only the controlling operator's actions reach the channel
(control.py), size-capped, rate-capped (token bucket; excess dropped), validated into channel samples (protocol.py),
checked for an increasing seq and a fresh timestamp (clock offset measured by pings; older than max_age_s: dropped,
never replayed) and stamped on arrival, so the channel's staleness timeouts measure link silence. A closed link
stops the robot at once, a silent one after the staleness timeout; unanswered pings close it after link_timeout_s.
"""

import asyncio
import concurrent.futures
import itertools
import logging
import ssl
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Optional, Tuple

from ..channel.consolidate import Channel
from ..channel.schema import Action, Observation, SafetySignal, now
from ..devices.web.ratelimit import TokenBucket
from ..lifecycle import LoopThread
from . import DEFAULT_PORT, auth
from .aio import abort, close_code, guard, peer_of, post, send
from .clock import ClockSync
from .control import ControlArbiter, Operator, part_state
from .protocol import (
    MAX_MESSAGE_BYTES,
    VERSION,
    ProtocolError,
    dumps,
    encode_observation,
    loads,
    number,
    parse_action,
    text,
)
from .streams import LinkStreams

log = logging.getLogger("telemoma.remote")

HELLO_TIMEOUT_S = 5.0
MAX_CONSECUTIVE_ERRORS = 50
_LOG_EVERY = 100


@dataclass(frozen=True)
class ServerSettings:
    host: str = "127.0.0.1"
    port: int = DEFAULT_PORT
    tls: bool = True
    cert_dir: str = ""  # "" = the phone page's ~/.cache/telemoma/web
    max_rate_hz: float = 200.0  # actions per second per connection (the operator loop sends 100)
    burst: float = 50.0
    max_age_s: float = 0.25  # older commands are dropped
    ping_hz: float = 5.0
    obs_hz: float = 20.0
    link_timeout_s: float = 3.0  # no pong for this long: the link is dead, close it
    reserve_s: float = 10.0
    max_connections: int = 8
    connect_rate_hz: float = 2.0  # new connections per second per address (burst 10)


class RemoteServer:
    def __init__(self, settings: ServerSettings, token: str, channel: Channel, robot_name: str,
                 arms: List[str], observe: Callable[[], Tuple[Optional[Observation], Optional[Action]]],
                 joints: Callable[[], Dict[str, float]] = dict, streams: Optional[LinkStreams] = None,
                 targets: Callable[[], Dict[str, Any]] = dict) -> None:
        self.settings = settings
        self._token = token
        self.channel = channel
        self.robot_name = robot_name
        self.arbiter = ControlArbiter(arms, settings.reserve_s)
        self.observe = observe
        self.joints = joints
        self.targets = targets
        self.streams = streams or LinkStreams(None)
        self.port = settings.port
        self.cert_path = ""
        self._ops: Dict[int, Operator] = {}
        self._syncs: Dict[int, ClockSync] = {}
        self._conn_buckets: Dict[str, TokenBucket] = {}
        self._open = 0
        self._numbers = itertools.count(1)  # connection serial numbers (the approval page names operators by them)
        self._aio = LoopThread("remote-server", log, "the remote server")
        self.stats = {"connections": 0, "refused": 0, "actions": 0, "late": 0, "invalid": 0, "rate_limited": 0}
        self.refusals: List[str] = []  # recent refusal reasons with peers (tests, status)
        self._refusal_kinds: Dict[Tuple[str, str], int] = {}

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> None:
        ctx = None
        if self.settings.tls:
            from ..devices.web.certs import default_cert_dir, ensure_certificate, fingerprint, server_context

            self.cert_path, key = ensure_certificate(self.settings.cert_dir or default_cert_dir())
            ctx = server_context(self.cert_path, key)
            self.fingerprint = fingerprint(self.cert_path)
        error = self._aio.start(lambda: self._serve(ctx))
        if error:
            raise RuntimeError(error)
        scheme = "wss" if ctx else "ws"
        log.info("remote server for %s at %s://%s:%d%s", self.robot_name, scheme, self.settings.host, self.port,
                 f" (certificate SHA-256 {self.fingerprint})" if ctx else " WITHOUT TLS")

    def stop(self) -> None:
        self._aio.stop()

    def call(self, fn: Callable[[], Any]) -> None:
        """Run fn on the server loop (from any thread)."""
        self._aio.call(fn)

    def submit(self, fn: Callable[[], Any]) -> "Optional[concurrent.futures.Future[Any]]":
        """Run fn on the server loop (from any thread); its outcome as a future (None: not running)."""
        async def run() -> Any:
            return fn()

        return self._aio.submit(run())

    async def _serve(self, ctx: Optional[ssl.SSLContext]) -> None:
        from websockets.asyncio.server import serve

        ws_log = logging.getLogger("telemoma.remote.ws")
        if ws_log.level == logging.NOTSET:
            ws_log.setLevel(logging.ERROR)  # handshake failures of hostile clients are ours to log
        try:
            server = await serve(self._handle, self.settings.host, self.settings.port, ssl=ctx,
                                 process_request=self._admit, max_size=MAX_MESSAGE_BYTES, max_queue=16,
                                 ping_interval=None, logger=ws_log, compression=None)
        except OSError as exc:
            self._aio.ready(f"cannot listen on {self.settings.host}:{self.settings.port}: {exc.strerror or exc}")
            return
        self.port = server.sockets[0].getsockname()[1] if server.sockets else self.port
        self._aio.ready()
        ticker = asyncio.ensure_future(guard(self._tick(), "state sender"))
        await self._aio.stopped()
        ticker.cancel()
        server.close()
        await server.wait_closed()

    # ------------------------------------------------------------------ admission and auth
    def _refused(self, peer: str, why: str) -> None:
        self.stats["refused"] += 1
        n = self.stats["refused"]
        self.refusals = (self.refusals + [f"{peer}: {why}"])[-50:]
        key = (peer.rsplit(":", 1)[0], why.split(":", 1)[0][:40])  # per address and kind: one flood hides no other
        kinds = self._refusal_kinds = self._refusal_kinds if len(self._refusal_kinds) < 4096 else {}  # bounded
        k = kinds[key] = kinds.get(key, 0) + 1
        if k <= 3 or k % _LOG_EVERY == 0:
            log.warning("refused %s: %s%s", peer, why, f" ({n} refusals so far)" if n > 20 else "")

    def _admit(self, connection: Any, request: Any) -> Any:
        """Before the WebSocket handshake: per-address connection rate and the connection cap."""
        addr = connection.remote_address[0] if connection.remote_address else "?"
        peer = peer_of(connection)
        bucket = self._conn_buckets.get(addr)
        if bucket is None:
            if len(self._conn_buckets) > 1000:
                self._conn_buckets.clear()
            bucket = self._conn_buckets[addr] = TokenBucket(self.settings.connect_rate_hz, 10.0)
        if not bucket.allow():
            self._refused(peer, "too many connection attempts")
            return connection.respond(429, "too many connection attempts\n")
        if self._open >= self.settings.max_connections:
            self._refused(peer, f"{self._open} connections already open")
            return connection.respond(503, "too many connections\n")
        return None

    async def _refuse(self, ws: Any, peer: str, why: str, code: int = 1008) -> None:
        self._refused(peer, why)
        try:
            await ws.send(dumps({"type": "error", "message": why, "fatal": True}))
            await asyncio.wait_for(ws.close(code, why[:100]), 1.0)
        except Exception:
            pass

    async def _hello(self, ws: Any, peer: str) -> Optional[Operator]:
        from websockets.exceptions import ConnectionClosed

        nonce = auth.new_nonce()
        await ws.send(dumps({"type": "challenge", "v": VERSION, "nonce": nonce, "robot": self.robot_name}))
        try:
            msg = loads(await asyncio.wait_for(ws.recv(), HELLO_TIMEOUT_S))
            if msg["type"] != "hello":
                raise ProtocolError("the first message must be a hello")
            if msg.get("v") != VERSION:
                raise ProtocolError(f"protocol version {msg.get('v')!r}; this robot speaks {VERSION}")
            cid, name = text(msg, "id", "hello", 64), text(msg, "name", "hello", 64, "operator")
            mac = text(msg, "mac", "hello", 64, "")
        except asyncio.TimeoutError:
            await self._refuse(ws, peer, f"no hello within {HELLO_TIMEOUT_S:.0f} s")
            return None
        except ProtocolError as exc:
            await self._refuse(ws, peer, f"bad hello: {exc}")
            return None
        except ConnectionClosed as exc:
            if close_code(exc) == 1009:
                self._refused(peer, f"hello larger than {MAX_MESSAGE_BYTES} bytes")
            return None
        if not mac or not auth.verify(self._token, nonce, cid, mac):
            await self._refuse(ws, peer, "missing or wrong token" if mac else "no token given")
            return None
        return Operator(peer=peer, client_id=cid, name=name or "operator", ws=ws, last_pong=now(),
                        number=next(self._numbers))

    # ------------------------------------------------------------------ connections
    async def _handle(self, ws: Any) -> None:
        from websockets.exceptions import ConnectionClosed

        peer = peer_of(ws)
        self._open += 1
        self.stats["connections"] += 1
        op: Optional[Operator] = None
        try:
            op = await self._hello(ws, peer)
            if op is None:
                return
            t = now()
            role = self.arbiter.join(op, t)
            if role.startswith("replaced:"):
                for key, other in list(self._ops.items()):
                    if other.peer == role.split(":", 1)[1] and other is not op:
                        self._ops.pop(key, None)
                        asyncio.ensure_future(abort(other.ws, "replaced by a new connection of the same operator"))
                self._stop_robot(f"remote:{op.name}")
            self._ops[id(op)] = op
            self._syncs[id(op)] = sync = ClockSync()
            log.info("operator %s connected from %s as %s", op.name, peer, op.role)
            await ws.send(dumps({"type": "welcome", "robot": self.robot_name, "role": op.role,
                                 "arms": self.arbiter.arms, "cameras": self.streams.names(),
                                 "max_rate_hz": self.settings.max_rate_hz,
                                 "max_age_ms": self.settings.max_age_s * 1e3}))
            pinger = asyncio.ensure_future(guard(self._pinger(op, sync), "pinger"))
            try:
                await self._receive(op, sync)
            finally:
                pinger.cancel()
                self.streams.close(id(op))
        except ConnectionClosed as exc:
            if close_code(exc) == 1009 and op is not None:
                self._refused(peer, f"message larger than {MAX_MESSAGE_BYTES} bytes: connection closed")
        finally:
            self._open -= 1
            if op is not None and self._ops.pop(id(op), None) is not None:
                self._syncs.pop(id(op), None)
                if self.arbiter.leave(op, now(), op.signed_off):
                    self._stop_robot(f"remote:{op.name}")
                log.info("operator %s (%s) disconnected", op.name, peer)

    def _stop_robot(self, source: str) -> None:
        for s in self.arbiter.stop_samples(source, now()):
            self.channel.submit(s)

    def control_changed(self, new: Optional[Operator]) -> None:
        """Tell every operator its role after control moved; the robot stops for the hand-over."""
        if new is None:
            return
        self._stop_robot(f"remote:{new.name}")
        for op in self._ops.values():
            self.tell_role(op)

    def tell_role(self, op: Operator) -> None:
        post(op.ws, dumps({"type": "role", "role": op.role, "request": op.request}))

    async def _receive(self, op: Operator, sync: ClockSync) -> None:
        s = self.settings
        bucket = TokenBucket(s.max_rate_hz, s.burst)
        last_seq, consecutive, flood, win_t = -1, 0, 0, now()
        source = f"remote:{op.name}"
        async for raw in op.ws:
            t = now()
            if not bucket.allow():
                self.stats["rate_limited"] += 1
                op.counts["rate_limited"] += 1
                if t - win_t > 1.0:  # drops counted per second: the allowed trickle must not reset it
                    win_t, flood = t, 0
                flood += 1
                if flood % _LOG_EVERY == 1:
                    log.warning("operator %s sends faster than %.0f messages/s: dropping the excess (%d so far)",
                                op.label, s.max_rate_hz, op.counts["rate_limited"])
                if flood > 4 * s.max_rate_hz:
                    await self._refuse(op.ws, op.peer, "flooding: message rate far above the cap")
                    return
                continue
            try:
                msg = loads(raw)
                kind = msg["type"]
                if kind == "action":
                    seq, tc, samples, estop = parse_action(msg, source, t, self.arbiter.arms)
                    if seq <= last_seq:
                        op.counts["replayed"] += 1
                        raise ProtocolError(f"seq {seq} after {last_seq}: replayed or reordered action dropped")
                    last_seq = seq
                    self._on_action(op, sync, seq, tc, samples, estop, t)
                elif kind == "pong":
                    if sync.add(number(msg, "ts", "pong"), number(msg, "tc", "pong"), t) is not None:
                        op.last_pong = t
                elif kind == "estop":
                    self.channel.submit(SafetySignal(source=source, estop=True))
                elif kind == "reset" and op.role == "controller":
                    self.channel.submit(SafetySignal(source=source, reset=True))
                elif kind == "release":
                    self.control_changed(self.arbiter.release(op, "released"))
                elif kind == "take":
                    if self.arbiter.take(op, t):
                        self.control_changed(op)
                    else:
                        self.tell_role(op)  # its request waits for the robot operator (or it has control)
                elif kind == "video":
                    self.streams.request(id(op), op.ws, msg)
                elif kind == "bye":
                    op.signed_off = True
                    return
                else:
                    raise ProtocolError(f"unknown or not allowed message type {kind!r}")
                consecutive = 0
            except (ProtocolError, TypeError, ValueError) as exc:
                consecutive += 1
                self.stats["invalid"] += 1
                op.counts["invalid"] += 1
                if op.counts["invalid"] % _LOG_EVERY == 1:
                    log.warning("operator %s: invalid message dropped (%s); %d so far", op.label, exc,
                                op.counts["invalid"])
                await send(op.ws, dumps({"type": "error", "message": str(exc)[:300]}))
                if consecutive >= MAX_CONSECUTIVE_ERRORS:
                    await self._refuse(op.ws, op.peer, f"{consecutive} invalid messages in a row")
                    return

    def _on_action(self, op: Operator, sync: ClockSync, seq: int, tc: float, samples: List[Any],
                   estop: bool, t: float) -> None:
        if estop:  # any authenticated operator may stop the robot
            self.channel.submit(SafetySignal(source=f"remote:{op.name}", estop=True))
        if op.role != "controller":
            op.counts["ignored"] += 1
            if op.counts["ignored"] == 1:
                log.warning("operator %s sends actions but does not have control: ignored", op.label)
            return
        if not sync.ready:
            return  # no clock offset yet: its age cannot be judged
        age = t - (tc - sync.offset)
        if age > self.settings.max_age_s or age < -max(0.05, sync.rtt):
            self.stats["late"] += 1
            op.counts["late"] += 1
            if op.counts["late"] % _LOG_EVERY == 1:
                log.warning("operator %s: action %d is %.0f ms old (limit %.0f ms): dropped (%d so far)", op.label,
                            seq, age * 1e3, self.settings.max_age_s * 1e3, op.counts["late"])
            return
        for s in self.arbiter.gate(samples):
            self.channel.submit(s)
        self.stats["actions"] += 1
        op.counts["actions"] += 1
        post(op.ws, dumps({"type": "ack", "seq": seq, "t": tc}))

    async def _pinger(self, op: Operator, sync: ClockSync) -> None:
        """Pings at ping_hz; never waits on a send (a dead link's buffer fills up and send blocks)."""
        period = 1.0 / self.settings.ping_hz
        k = 0
        while True:
            silent = now() - op.last_pong
            if silent > self.settings.link_timeout_s:
                log.warning("operator %s: no answer to pings for %.1f s: link considered lost", op.label, silent)
                await abort(op.ws, "link lost")
                return
            k += 1
            status = sync.summary()
            post(op.ws, dumps({"type": "ping", "id": k, "ts": now(), "role": op.role, "request": op.request,
                                "offset_ms": status["offset_ms"], "rtt_ms": status["rtt_p50_ms"],
                                "counts": op.counts, "events": self.arbiter.events[-3:],
                                "reengage": sorted(self.arbiter.need_release)}))
            await asyncio.sleep(period)

    async def _tick(self) -> None:
        """State to every operator at obs_hz; reservations that ran out."""
        period = 1.0 / self.settings.obs_hz
        while True:
            await asyncio.sleep(period)
            self.control_changed(self.arbiter.expire(now()))
            if not self._ops:
                continue
            obs, action = self.observe()
            if obs is None:
                continue
            msg = encode_observation(obs, self.joints())
            msg["parts"] = part_state(action, self.arbiter)
            msg["targets"] = self.targets()
            msg["estop"] = bool(action.estopped) if action is not None else False
            msg["controller"] = self.arbiter.controller.label if self.arbiter.controller else ""
            raw = dumps(msg)
            for op in list(self._ops.values()):
                post(op.ws, raw)
