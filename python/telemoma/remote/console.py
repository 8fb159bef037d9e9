"""The operator console: a web page beside the devices (camera streams, 3-D view, part states,
latency, e-stop), served by `telemoma teleop --remote` and, with --console, by local teleop.

It listens on loopback by default over plain HTTP (the page and the process are on the operator's
own machine); the WebSocket needs the per-run key printed with the URL and a same-origin page, so
another local page cannot press buttons. The e-stop (button or space bar) latches the operator
side's channel and tells the robot side at once, which latches its own.
"""

import asyncio
import logging
import os
import secrets
from typing import Any, Dict, Optional, Tuple

from ..lifecycle import LoopThread
from .console_sources import ConsoleSource, LocalConsoleSource, RemoteConsoleSource
from .protocol import ProtocolError, dumps, encode_frame, loads

log = logging.getLogger("telemoma.remote")

STATIC_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "static")
PAGES: Dict[str, Tuple[str, str]] = {
    "/": ("console.html", "text/html; charset=utf-8"),
    "/static/console.js": ("console.js", "text/javascript; charset=utf-8"),
    "/static/console.css": ("console.css", "text/css; charset=utf-8"),
}
STATE_HZ = 10.0
MAX_BUFFERED_BYTES = 256 * 1024


def parse_where(where: str) -> Tuple[str, int]:
    host, _, port = where.rpartition(":")
    try:
        p = int(port)
    except ValueError:
        raise ValueError(f"--console {where}: expected [HOST:]PORT or off") from None
    if not 0 <= p <= 65535:
        raise ValueError(f"--console {where}: port out of range")
    return host or "127.0.0.1", p


class ConsoleServer:
    def __init__(self, source: ConsoleSource, where: str = "127.0.0.1:8600", scene: bool = True) -> None:
        self.source = source
        self.host, self.port = parse_where(where)
        self.key = secrets.token_urlsafe(12)
        self.want_scene = scene
        self.scene: Any = None
        self._aio = LoopThread("console", log, "the console")
        self.clients = 0
        self.estops = 0
        self.estop_at = 0.0  # monotonic time the last console e-stop arrived

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}/?key={self.key}"

    def start(self) -> None:
        if self.want_scene:
            try:
                from .scene3d import RobotScene

                self.scene = RobotScene(self.source.robot, host="127.0.0.1", port=0)
            except ImportError:
                log.warning("operator console: no 3-D view (install viser: .venv/bin/pip install viser)")
            except (OSError, ValueError, RuntimeError) as exc:
                log.warning("operator console: no 3-D view (%s)", exc)
        error = self._aio.start(self._serve)
        if error:
            raise RuntimeError(error)
        log.info("operator console at %s", self.url)
        print(f"operator console: {self.url}", flush=True)

    def stop(self) -> None:
        self._aio.stop()
        if self.scene is not None:
            self.scene.stop()
            self.scene = None

    async def _serve(self) -> None:
        from websockets.asyncio.server import serve

        ws_log = logging.getLogger("telemoma.remote.console.ws")
        ws_log.setLevel(logging.ERROR)
        try:
            server = await serve(self._handle, self.host, self.port, process_request=self._http,
                                 max_size=4096, logger=ws_log, compression=None)
        except OSError as exc:
            self._aio.ready(f"cannot serve the console on {self.host}:{self.port}: {exc.strerror or exc}")
            return
        self.port = server.sockets[0].getsockname()[1] if server.sockets else self.port
        self._aio.ready()
        scene = asyncio.ensure_future(self._scene_loop())
        await self._aio.stopped()
        scene.cancel()
        server.close()
        await server.wait_closed()

    def _http(self, connection: Any, request: Any) -> Any:
        from websockets.datastructures import Headers
        from websockets.http11 import Response

        path, _, query = request.path.partition("?")
        if path == "/ws":
            origin = request.headers.get("Origin")
            if f"key={self.key}" not in query.split("&") or (origin and origin != f"http://{self.host}:{self.port}"):
                log.warning("console: refused a WebSocket from %s (wrong key or foreign origin %s)",
                            connection.remote_address, origin)
                return connection.respond(403, "forbidden\n")
            return None
        page = PAGES.get(path)
        headers = Headers()
        headers["Cache-Control"] = "no-store"
        headers["X-Content-Type-Options"] = "nosniff"
        if page is None:
            return Response(404, "Not Found", headers, b"not found\n")
        with open(os.path.join(STATIC_DIR, page[0]), "rb") as f:
            body = f.read()
        headers["Content-Type"] = page[1]
        view = f"http://127.0.0.1:{self.scene.port}" if self.scene is not None else ""
        headers["Content-Security-Policy"] = (f"default-src 'self'; img-src 'self' blob: data:; "
                                              f"frame-src {view or 'none'}; connect-src 'self'")
        return Response(200, "OK", headers, body)

    async def _handle(self, ws: Any) -> None:
        self.clients += 1
        sender = asyncio.ensure_future(self._push(ws))
        try:
            async for raw in ws:
                try:
                    self._command(loads(raw))
                except ProtocolError as exc:
                    await ws.send(dumps({"type": "error", "message": str(exc)}))
        except Exception:  # the page closed
            pass
        finally:
            sender.cancel()
            self.clients -= 1

    def _command(self, msg: Dict[str, Any]) -> None:
        kind = msg["type"]
        if kind == "estop":
            import time

            self.estop_at = time.monotonic()
            self.estops += 1
            log.error("EMERGENCY STOP from the operator console")
            self.source.estop()
        elif kind == "reset":
            self.source.reset()
        elif kind in ("release", "take"):
            self.source.control(kind)
        elif kind == "video":
            self.source.video({k: v for k, v in msg.items() if k != "type"})
        elif kind == "record":
            self.source.record(str(msg.get("what", "")))
        else:
            raise ProtocolError(f"unknown console command {kind!r}")

    async def _push(self, ws: Any) -> None:
        sent: Dict[str, Any] = {}
        period = 1.0 / STATE_HZ
        transport = getattr(ws, "transport", None)
        while True:
            try:
                st = self.source.state()
            except Exception:  # a bug here must show, not silently end the page's updates
                log.exception("operator console: cannot build the state")
                await asyncio.sleep(1.0)
                continue
            st["type"] = "state"
            st["view_url"] = f"http://127.0.0.1:{self.scene.port}/" if self.scene is not None else ""
            st["console_estops"] = self.estops
            await ws.send(dumps(st))
            for cam, (key, jpeg, header) in self.source.frames().items():
                if sent.get(cam) == key:
                    continue
                if transport is not None and transport.get_write_buffer_size() > MAX_BUFFERED_BYTES:
                    break  # the page is behind: skip frames, never queue them
                sent[cam] = key
                await ws.send(encode_frame(header, jpeg))
            await asyncio.sleep(period / 2)

    async def _scene_loop(self) -> None:
        while self.scene is not None:
            try:
                joints, base, targets = self.source.scene()
                await asyncio.get_event_loop().run_in_executor(None, self.scene.update, joints, base, targets)
            except Exception as exc:  # the view must not take the console down
                log.debug("3-D view update failed: %s", exc)
            await asyncio.sleep(0.1)


def start_local_console(session: Any, where: str) -> Optional[ConsoleServer]:
    """The console of a local (one-node) teleop session, or None if it cannot start."""
    try:
        c = ConsoleServer(LocalConsoleSource(session), where)
        c.start()
        return c
    except (RuntimeError, ValueError, OSError) as exc:
        log.error("operator console: %s", exc)
        return None


__all__ = ["ConsoleServer", "RemoteConsoleSource", "start_local_console"]
