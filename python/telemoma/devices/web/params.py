"""The phone / Quest-browser devices' side of the web server: their parameters (server and
connection supervision, declared once: the devices' schemas and `telemoma devices --params phone`
come from here) and their lifecycle (acquire the shared server on start, release it on stop).
Defaults are the secure ones (docs/security.md): loopback, a token per start, connection caps."""

import time
from typing import Any, Mapping, Optional

from ...config.params import Schema, integer, number, text
from ..vr_msgs import load_raw_message_types
from .access import check_token_setting, resolve_host
from .endpoint import Endpoint, ServerSettings
from .server import WebServer


def _token(v: str) -> str:
    check_token_setting("", v)  # '' (a random one per start), 'none', or 8-256 printable characters
    return v


def _host(v: str) -> str:
    return resolve_host(v)  # an interface name (wlan0) becomes its address


WEB_PARAMS = Schema(
    text("host", ServerSettings.host, check=_host,
         help="where to listen: 127.0.0.1 (this machine), an address or interface (wlan0), 0.0.0.0 (all)"),
    integer("port", ServerSettings.port, 0, 65535, help="shared by every phone/Quest device on that port"),
    text("cert_dir", "", help="TLS certificate directory (default ~/.cache/telemoma/web)"),
    text("token", ServerSettings.token, check=_token,
         help="'' = a random token per start (required; URL on the terminal), 'none' = no token (warned)"),
    number("silence_ms", 300.0, 50.0, 10000.0, help="no message for this long disengages the arm"),
    number("max_age_ms", 200.0, 20.0, 5000.0, help="a message older than this (sender's clock) is dropped"),
    number("max_rate_hz", 100.0, 1.0, 1000.0, help="per-connection message rate limit"),
    number("burst", 20.0, 1.0, 1000.0, help="messages the rate limit lets through at once"),
    integer("max_connections", ServerSettings.max_connections, 1, 10000,
            help="open connections in all (checked before TLS)"),
    integer("max_connections_per_address", ServerSettings.max_per_address, 1, 10000,
            help="open connections from one client address"),
    number("handshake_ms", ServerSettings.handshake_s * 1000.0, 100.0, 60000.0,
           help="TLS + WebSocket handshake deadline"),
)


def server_settings(values: Mapping[str, Any]) -> ServerSettings:
    """The server a device asks for, from its validated params."""
    return ServerSettings(host=values["host"] or ServerSettings.host, port=values["port"],
                          cert_dir=values["cert_dir"] or "", token=values["token"] or "",
                          max_connections=values["max_connections"],
                          max_per_address=values["max_connections_per_address"],
                          handshake_s=values["handshake_ms"] / 1000.0)


def configure_endpoint(endpoint: Endpoint, values: Mapping[str, Any]) -> None:
    """An endpoint's connection supervision from its device's validated params."""
    endpoint.silence_s = values["silence_ms"] / 1000.0
    endpoint.max_age_s = values["max_age_ms"] / 1000.0
    endpoint.rate_hz = values["max_rate_hz"]
    endpoint.burst = values["burst"]


class ServedEndpoint(Endpoint):
    """An endpoint device's lifecycle: `serve` on start (the URL to open), `stop_serving` on stop."""

    server: Optional[WebServer] = None
    server_settings: ServerSettings = ServerSettings()

    def serve(self, page: str) -> str:
        load_raw_message_types()
        self.server = WebServer.acquire(self.server_settings, self)
        return self.server.how_to_open(page)  # (never the token: it is shown once, on the terminal)

    def stop_serving(self) -> None:
        if self.server is not None:
            self.server.release(self)
            self.server = None
        self.on_silent("stopped", time.monotonic())
