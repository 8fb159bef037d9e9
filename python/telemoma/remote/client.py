"""The operator side's link to `telemoma remote serve`: connect, authenticate, reconnect with backoff.

Its asyncio loop runs in a thread. `send_action` never blocks the caller: the newest action waits in
a one-slot mailbox (an unsent one is merged into it, so relative motion is neither lost nor sent
twice) and goes out as soon as the socket has room; nothing is queued behind a slow link. Pings from
the server are answered at once, so the server measures the clock offset and round trip; the client
measures the action round trip from the server's acks. Camera frames are kept newest-only.
"""

import asyncio
import logging
import os
import ssl
import threading
import uuid
from collections import deque
from dataclasses import dataclass, field
from typing import Any, Callable, Deque, Dict, List, Optional, Tuple

from ..channel.schema import Action, Observation, now
from . import auth
from .protocol import (
    VERSION,
    ProtocolError,
    decode_frame,
    decode_observation,
    dumps,
    encode_action,
    loads,
    merge_unsent,
)

log = logging.getLogger("telemoma.remote")

MAX_BACKOFF_S = 2.0
SILENCE_S = 2.0  # the server sends state at 20 Hz: this long without anything, the link is dead


@dataclass
class ClientSettings:
    url: str
    token: str
    name: str = "operator"
    fingerprint: str = ""  # pin the server certificate (SHA-256 hex); "" = trust on first use
    known_hosts: str = ""  # "" = ~/.config/telemoma/remote/known_robots
    video: List[Dict[str, Any]] = field(default_factory=list)  # video requests sent on every connect
    rt_priority: int = 0  # SCHED_RR for the link's thread (realtime.py); 0 = normal scheduling


@dataclass
class Frame:
    camera: str
    jpeg: bytes
    header: Dict[str, Any]
    received: float  # local clock
    age_s: float  # capture -> received, through the measured clock offset


class RemoteLink:
    def __init__(self, settings: ClientSettings, on_frame: Optional[Callable[[Frame], None]] = None) -> None:
        self.s = settings
        self.client_id = uuid.uuid4().hex
        self.on_frame = on_frame
        self.robot = ""
        self.arms: List[str] = []
        self.cameras: List[str] = []
        self.role = ""
        self.request = ""  # "pending": a take-over request waits for the robot operator; "refused"
        self.connected = False
        self.welcomed = threading.Event()
        self.fatal = ""  # a refusal that reconnecting will not fix (wrong token, changed certificate)
        self.observation: Optional[Observation] = None
        self.parts: Dict[str, Any] = {}
        self.targets: Dict[str, Tuple[str, List[float]]] = {}  # side -> (arm base link, commanded xyz)
        self.robot_estopped = False
        self.controller = ""
        self.status: Dict[str, Any] = {}
        self.offset_s = 0.0  # client clock - server clock, as the server measured it
        self.frames: Dict[str, Frame] = {}
        self.frame_ages: Deque[float] = deque(maxlen=2000)
        self.rtts: Deque[float] = deque(maxlen=2000)
        self.connects = 0
        self.disconnected_at: Optional[float] = None
        self.reconnect_s: List[float] = []
        self._sent_at: Dict[int, float] = {}
        self._seq = 0
        self._pending: Optional[Dict[str, Any]] = None
        self._lock = threading.Lock()
        self._wake: Optional[asyncio.Event] = None
        self._control: Deque[str] = deque(maxlen=16)  # estop / reset / release / video messages
        self._loop: Optional[asyncio.AbstractEventLoop] = None
        self._stopping = False
        self._thread: Optional[threading.Thread] = None

    # ------------------------------------------------------------------ caller side (any thread)
    def start(self) -> None:
        self._thread = threading.Thread(target=self._main, name="remote-link", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Sign off (the robot side stops the robot and frees control) and close."""
        self._stopping = True  # the sender sends what is queued (the bye), then closes
        if self.connected:
            self.send_control("bye")
        self._kick()
        if self._thread is not None:
            self._thread.join(timeout=3.0)
            self._thread = None

    def send_action(self, action: Action) -> None:
        msg = encode_action(action, 0)
        with self._lock:
            if self._pending is not None:
                msg = merge_unsent(self._pending, msg)
            self._pending = msg
        self._kick()

    def send_control(self, kind: str, **fields: Any) -> None:
        """estop / reset / release / take / video (sent before the next action)."""
        self._control.append(dumps(dict(type=kind, **fields)))
        self._kick()

    def _kick(self) -> None:
        loop, wake = self._loop, self._wake
        if loop is not None and wake is not None:
            try:
                loop.call_soon_threadsafe(wake.set)
            except RuntimeError:  # loop closed
                pass

    def summary(self) -> Dict[str, Any]:
        import numpy as np

        r = np.array(self.rtts) * 1e3 if self.rtts else np.array([float("nan")])
        f = np.array(self.frame_ages) * 1e3 if self.frame_ages else np.array([float("nan")])
        return {"connected": self.connected, "role": self.role, "request": self.request, "robot": self.robot,
                "action_rtt_ms": {"p50": float(np.percentile(r, 50)), "p99": float(np.percentile(r, 99)),
                                  "last": float(r[-1])},
                "frame_age_ms": {"p50": float(np.percentile(f, 50)), "p99": float(np.percentile(f, 99)),
                                 "last": float(f[-1])},
                "offset_ms": self.offset_s * 1e3, "server_rtt_ms": self.status.get("rtt_ms"),
                "connects": self.connects, "reconnect_s": self.reconnect_s[-5:],
                "reengage": self.status.get("reengage", []), "events": self.status.get("events", []),
                "counts": self.status.get("counts", {})}

    # ------------------------------------------------------------------ loop side
    def _main(self) -> None:
        from .. import realtime

        realtime.apply(self.s.rt_priority, "remote link")
        loop = asyncio.new_event_loop()
        self._loop = loop
        self._wake = asyncio.Event()
        try:
            loop.run_until_complete(self._run())
        finally:
            loop.close()

    def _ssl(self) -> Optional[ssl.SSLContext]:
        if not self.s.url.startswith("wss://"):
            return None
        ctx = ssl.SSLContext(ssl.PROTOCOL_TLS_CLIENT)
        ctx.minimum_version = ssl.TLSVersion.TLSv1_2
        ctx.check_hostname = False
        ctx.verify_mode = ssl.CERT_NONE  # a self-signed certificate: checked by fingerprint below
        return ctx

    async def _run(self) -> None:
        from websockets.asyncio.client import connect

        backoff = 0.1
        while not self._stopping:
            try:
                async with connect(self.s.url, ssl=self._ssl(), open_timeout=5.0, ping_interval=None,
                                   max_size=4 * 1024 * 1024, compression=None, close_timeout=1.0,
                                   max_queue=64) as ws:
                    backoff = 0.1
                    await self._session(ws)
            except auth.AuthError as exc:
                self.fatal = str(exc)
                log.error("%s", exc)
                return
            except (OSError, asyncio.TimeoutError, ProtocolError, Exception) as exc:  # noqa: B014
                if self._stopping:
                    return
                if self.connected or self.disconnected_at is None:
                    log.warning("remote link to %s: %s", self.s.url, _why(exc))
            if self.connected and self._stopping:
                self.connected = False
                return
            if self.connected:
                self.connected = False
                self.disconnected_at = now()
                log.warning("remote link to %s lost: reconnecting (arms resume only after you re-engage)", self.s.url)
            elif self.disconnected_at is None:
                self.disconnected_at = now()
            if self.fatal or self._stopping:
                return
            await asyncio.sleep(backoff)
            backoff = min(MAX_BACKOFF_S, backoff * 2)

    async def _session(self, ws: Any) -> None:
        where = self.s.url.split("://", 1)[1].split("/", 1)[0]
        ssl_obj = ws.transport.get_extra_info("ssl_object") if ws.transport is not None else None
        if ssl_obj is not None:
            auth.check_server_cert(ssl_obj.getpeercert(binary_form=True), where, self.s.fingerprint,
                                   self.s.known_hosts)
        ch = loads(await asyncio.wait_for(ws.recv(), 5.0))
        if ch["type"] == "error":
            raise ProtocolError(str(ch.get("message", "refused")))
        if ch["type"] != "challenge" or not isinstance(ch.get("nonce"), str):
            raise ProtocolError("the server did not send a challenge: is this a TeleMoMa remote server?")
        await ws.send(dumps({"type": "hello", "v": VERSION, "id": self.client_id, "name": self.s.name,
                             "mac": auth.response(self.s.token, ch["nonce"], self.client_id)}))
        w = loads(await asyncio.wait_for(ws.recv(), 5.0))
        if w["type"] == "error":
            why = str(w.get("message", "refused"))
            if "token" in why:
                raise auth.AuthError(f"the robot refused the connection: {why} (check --token-file)")
            raise ProtocolError(why)
        if w["type"] != "welcome":
            raise ProtocolError(f"expected a welcome, got {w['type']!r}")
        self.robot, self.role = str(w.get("robot", "")), str(w.get("role", ""))
        self.arms, self.cameras = list(w.get("arms", [])), list(w.get("cameras", []))
        if self.disconnected_at is not None and self.connects:
            self.reconnect_s.append(now() - self.disconnected_at)
            log.info("remote link back after %.2f s", self.reconnect_s[-1])
        self.connects += 1
        self.connected = True
        self.disconnected_at = None
        self.welcomed.set()
        log.info("connected to %s at %s as %s", self.robot, self.s.url, self.role)
        with self._lock:
            self._pending = None  # an action from before the link came back is not sent
        for v in self.s.video:  # camera "*": every camera the robot has
            for cam in (self.cameras if v.get("camera") == "*" else [v.get("camera")]):
                if cam in self.cameras:
                    await ws.send(dumps(dict(v, type="video", camera=cam)))
        sender = asyncio.ensure_future(self._guarded_sender(ws))
        try:
            while True:
                try:
                    raw = await asyncio.wait_for(ws.recv(), SILENCE_S)
                except asyncio.TimeoutError:
                    log.warning("nothing from the robot for %.1f s: link considered lost", SILENCE_S)
                    if ws.transport is not None:
                        ws.transport.abort()  # a dead link: no closing handshake to wait for
                    return
                self._on_message(ws, raw)
        finally:
            sender.cancel()

    def _on_message(self, ws: Any, raw: Any) -> None:
        t = now()
        if isinstance(raw, bytes):
            header, jpeg = decode_frame(raw)
            cam = str(header.get("camera", ""))
            age = t - (float(header.get("t", t)) + self.offset_s)
            f = Frame(cam, jpeg, header, t, age)
            self.frames[cam] = f
            self.frame_ages.append(age)
            if self.on_frame is not None:
                self.on_frame(f)
            return
        msg = loads(raw)
        kind = msg["type"]
        if kind == "ping":
            asyncio.ensure_future(_send(ws, dumps({"type": "pong", "id": msg.get("id"), "ts": msg.get("ts"),
                                                   "tc": t})))
            self.offset_s = float(msg.get("offset_ms", 0.0)) / 1e3
            self.role = str(msg.get("role", self.role))
            self.request = str(msg.get("request", ""))
            self.status = msg
        elif kind == "ack":
            sent = self._sent_at.pop(int(msg.get("seq", -1)), None)
            if sent is not None:
                self.rtts.append(t - sent)
        elif kind == "obs":
            self.observation = decode_observation(msg, t)
            self.parts = msg.get("parts", {})
            self.targets = _targets(msg.get("targets"))
            self.robot_estopped = bool(msg.get("estop", False))
            self.controller = str(msg.get("controller", ""))
        elif kind == "role":
            role, request = str(msg.get("role", "")), str(msg.get("request", ""))
            if role != self.role or request != self.request:
                log.warning("you are now %s of %s%s", "in control" if role == "controller" else "waiting", self.robot,
                            {"pending": " (your take-over request waits for the robot operator's approval)",
                             "refused": " (the robot operator refused your take-over request)"}.get(request, ""))
            self.role, self.request = role, request
        elif kind == "error":
            log.warning("the robot says: %s", str(msg.get("message", ""))[:300])

    async def _guarded_sender(self, ws: Any) -> None:
        try:
            await self._sender(ws)
        except asyncio.CancelledError:
            raise
        except Exception as exc:  # the connection broke: the receive loop sees the close
            log.debug("remote link sender stopped: %s", exc)

    async def _sender(self, ws: Any) -> None:
        assert self._wake is not None
        while True:
            await self._wake.wait()
            self._wake.clear()
            while self._control:
                await ws.send(self._control[0])
                self._control.popleft()
            if self._stopping:
                await ws.close(1000, "operator signed off")
                return
            with self._lock:
                msg, self._pending = self._pending, None
            if msg is None:
                continue
            self._seq += 1
            msg["seq"] = self._seq
            t = now()
            self._sent_at[self._seq] = t
            if len(self._sent_at) > 1000:
                for k in sorted(self._sent_at)[:500]:
                    del self._sent_at[k]
            await ws.send(dumps(msg))


def _targets(v: Any) -> Dict[str, Tuple[str, List[float]]]:
    out: Dict[str, Tuple[str, List[float]]] = {}
    if isinstance(v, dict):
        for side, t in v.items():
            if side in ("left", "right") and isinstance(t, list) and len(t) == 2 and isinstance(t[0], str) \
                    and isinstance(t[1], list) and len(t[1]) == 3 and all(isinstance(x, (int, float)) for x in t[1]):
                out[side] = (t[0][:128], [float(x) for x in t[1]])
    return out


async def _send(ws: Any, data: str) -> None:
    try:
        await ws.send(data)
    except Exception:  # closed: the receive loop handles it
        pass


def _why(exc: BaseException) -> str:
    text = str(exc) or type(exc).__name__
    return text.splitlines()[0][:200]


def read_settings(url: str, token_file: str, name: str = "", fingerprint: str = "") -> ClientSettings:
    if not (url.startswith("wss://") or url.startswith("ws://")):
        raise auth.AuthError(f"--remote {url}: expected wss://HOST:PORT (or ws:// inside a VPN/SSH tunnel)")
    token = os.environ.get("TELEMOMA_REMOTE_TOKEN") or auth.read_token(token_file or auth.default_token_path())
    import getpass

    return ClientSettings(url=url, token=token, name=(name or getpass.getuser() or "operator")[:64],
                          fingerprint=fingerprint)


__all__: Tuple[str, ...] = ("ClientSettings", "Frame", "RemoteLink", "read_settings")
