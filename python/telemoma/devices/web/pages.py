"""The static pages of the phone/Quest server: a fixed list, no file-system paths from the network."""

import os
from http import HTTPStatus
from typing import Any, Dict, Tuple

STATIC_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "static")
# URL path -> (file in static/, content type). Nothing else is served.
PAGES: Dict[str, Tuple[str, str]] = {
    "/": ("index.html", "text/html; charset=utf-8"),
    "/phone": ("phone.html", "text/html; charset=utf-8"),
    "/quest": ("quest.html", "text/html; charset=utf-8"),
    "/static/client.js": ("client.js", "text/javascript; charset=utf-8"),
    "/static/phone.js": ("phone.js", "text/javascript; charset=utf-8"),
    "/static/quest.js": ("quest.js", "text/javascript; charset=utf-8"),
    "/static/style.css": ("style.css", "text/css; charset=utf-8"),
}
WS_PATH = "/ws"
_BODIES: Dict[str, bytes] = {}


def http_response(connection: Any, request: Any) -> Any:
    """websockets' process_request: None continues with the WebSocket handshake on /ws."""
    from websockets.datastructures import Headers
    from websockets.http11 import Response

    path = request.path.split("?", 1)[0]
    if path == WS_PATH:
        return None
    headers = Headers()
    headers["Cache-Control"] = "no-store"
    headers["X-Content-Type-Options"] = "nosniff"
    headers["Referrer-Policy"] = "no-referrer"  # the page URL carries the token
    page = PAGES.get(path)
    if page is None:
        headers["Content-Type"] = "text/plain; charset=utf-8"
        return Response(404, "Not Found", headers, b"not found\n")
    body = _BODIES.get(page[0])
    if body is None:
        with open(os.path.join(STATIC_DIR, page[0]), "rb") as f:
            body = _BODIES[page[0]] = f.read()
    headers["Content-Type"] = page[1]
    headers["Content-Security-Policy"] = "default-src 'self'; connect-src 'self'; img-src 'self' data:"
    return Response(int(HTTPStatus.OK), "OK", headers, body)
