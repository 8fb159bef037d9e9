"""What a phone/Quest device offers the page server (Endpoint), the server's settings, and the probe."""

import abc
from dataclasses import dataclass
from typing import Any, Optional

from ..base import Probe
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


WEB_KINDS = ("phone", "quest_web")


def override_host(assignment: Any, host: str) -> Any:
    """The assignment with every phone/Quest device serving on `host` (`telemoma teleop --host`)."""
    import dataclasses

    devices = {n: (dataclasses.replace(s, params=dict(s.params, host=host)) if s.kind in WEB_KINDS else s)
               for n, s in assignment.devices.items()}
    return dataclasses.replace(assignment, devices=devices)
