"""The phone / Quest-browser devices' side of the web server: their parameters (server and
connection supervision, declared once: the devices' schemas and `telemoma devices --params phone`
come from here) and their lifecycle (acquire the shared server on start, release it on stop)."""

import time
from typing import Any, Mapping, Optional

from ...config.params import Schema, integer, number, text
from ..vr_msgs import load_raw_message_types
from .server import Endpoint, ServerSettings, WebServer


def _token(v: str) -> str:
    if v and (len(v) < 8 or len(v) > 256 or not v.isprintable() or " " in v):
        raise ValueError("a token must be 8-256 printable characters without spaces")
    return v


WEB_PARAMS = Schema(
    text("host", ServerSettings.host, help="address to listen on"),
    integer("port", ServerSettings.port, 0, 65535, help="shared by every phone/Quest device on that port"),
    text("cert_dir", "", help="TLS certificate directory (default ~/.cache/telemoma/web)"),
    text("token", ServerSettings.token, check=_token, help="the page URL must carry ?token=... when set"),
    number("silence_ms", 300.0, 50.0, 10000.0, help="no message for this long disengages the arm"),
    number("max_rate_hz", 100.0, 1.0, 1000.0, help="per-connection message rate limit"),
    number("burst", 20.0, 1.0, 1000.0, help="messages the rate limit lets through at once"),
)


def server_settings(values: Mapping[str, Any]) -> ServerSettings:
    """The server a device asks for, from its validated params."""
    return ServerSettings(host=values["host"] or ServerSettings.host, port=values["port"],
                          cert_dir=values["cert_dir"] or "", token=values["token"] or "")


def configure_endpoint(endpoint: Endpoint, values: Mapping[str, Any]) -> None:
    """An endpoint's connection supervision from its device's validated params."""
    endpoint.silence_s = values["silence_ms"] / 1000.0
    endpoint.rate_hz = values["max_rate_hz"]
    endpoint.burst = values["burst"]


class ServedEndpoint(Endpoint):
    """An endpoint device's lifecycle: `serve` on start (the URL to open), `stop_serving` on stop."""

    server: Optional[WebServer] = None
    server_settings: ServerSettings = ServerSettings()

    def serve(self, page: str) -> str:
        load_raw_message_types()
        self.server = WebServer.acquire(self.server_settings, self)
        return self.server.urls(page)[-1]

    def stop_serving(self) -> None:
        if self.server is not None:
            self.server.release(self)
            self.server = None
        self.on_silent("stopped", time.monotonic())
