"""What a phone/Quest device offers the page server (Endpoint), and the server's settings from params."""

import abc
from dataclasses import dataclass
from typing import Any, Optional

from ..base import DeviceError, Probe
from .access import check_token_setting, resolve_host
from .protocol import Message


def probe_web(kind: str, page: str) -> Probe:
    """Can this machine serve the page? (no hardware to find: the phone/Quest connects to us)"""
    missing = []
    try:
        from websockets.asyncio.server import serve  # noqa: F401
    except ImportError:
        missing.append("websockets>=13")
    try:
        import cryptography  # noqa: F401
    except ImportError:
        missing.append("cryptography")
    if missing:
        return Probe(kind, False, f"cannot serve the {page} page: install {' and '.join(missing)} "
                                  f"(.venv/bin/pip install ...)")
    return Probe(kind, True, f"ready: teleop serves https://127.0.0.1:8443/{page}?token=... by default "
                             f"(params.host or `teleop --host wlan0` to serve it on a network)")


class Endpoint(abc.ABC):
    """What a device offers the server: one connection at a time feeds it."""

    role: str = ""  # "phone" | "quest"
    side: Optional[str] = None  # the arm of a phone endpoint
    silence_s: float = 0.3
    max_age_s: float = 0.2
    rate_hz: float = 100.0
    burst: float = 20.0

    @abc.abstractmethod
    def on_message(self, msg: Message, stamp: float) -> None:
        """A validated pose/xr message (server thread). Exceptions are logged, not fatal."""

    @abc.abstractmethod
    def on_silent(self, reason: str, stamp: float) -> None:
        """The stream stopped or broke: disengage (idempotent)."""

    def describe(self) -> str:
        return f"{self.role} {self.side}" if self.side else self.role


@dataclass(frozen=True)
class ServerSettings:
    host: str = "127.0.0.1"  # loopback unless the config / --host names an address or interface
    port: int = 8443
    cert_dir: str = ""  # "" = ~/.cache/telemoma/web
    token: str = ""  # "" = a random one per start; "none" = no token (warned at every start)
    max_connections: int = 32  # open TCP connections in all (pages, sockets, pending handshakes)
    max_per_address: int = 8  # ... from one client address
    handshake_s: float = 5.0  # TLS + WebSocket handshake deadline (the hello has its own)

    @classmethod
    def read(cls, r: Any) -> "ServerSettings":
        """From a device's params (a vr_mapping.ParamReader)."""
        token = r.text("token", "") or ""
        try:
            check_token_setting(r.device, token)
        except ValueError as exc:
            raise DeviceError(f"device {r.device}: {exc}") from exc
        try:
            host = resolve_host(r.text("host", cls.host) or cls.host)
        except ValueError as exc:
            raise DeviceError(f"device {r.device}: params.host: {exc}") from exc
        return cls(host=host, port=int(r.number("port", cls.port, 0, 65535)),
                   cert_dir=r.text("cert_dir", "") or "", token=token,
                   max_connections=int(r.number("max_connections", cls.max_connections, 1, 10000)),
                   max_per_address=int(r.number("max_connections_per_address", cls.max_per_address, 1, 10000)),
                   handshake_s=r.number("handshake_ms", cls.handshake_s * 1000, 100.0, 60000.0) / 1000.0)


def configure_endpoint(endpoint: Endpoint, r: Any) -> None:
    """An endpoint's connection supervision from its device's params."""
    endpoint.silence_s = r.number("silence_ms", 300.0, 50.0, 10000.0) / 1000.0
    endpoint.max_age_s = r.number("max_age_ms", 200.0, 20.0, 5000.0) / 1000.0
    endpoint.rate_hz = r.number("max_rate_hz", 100.0, 1.0, 1000.0)
    endpoint.burst = r.number("burst", 20.0, 1.0, 1000.0)


WEB_KINDS = ("phone", "quest_web")


def override_host(assignment: Any, host: str) -> Any:
    """The assignment with every phone/Quest device serving on `host` (`telemoma teleop --host`)."""
    import dataclasses

    devices = {n: (dataclasses.replace(s, params=dict(s.params, host=host)) if s.kind in WEB_KINDS else s)
               for n, s in assignment.devices.items()}
    return dataclasses.replace(assignment, devices=devices)
