"""Per-connection camera senders on the server loop: newest frame, the client's settings, no queue."""

import asyncio
import logging
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Dict, List, Optional, Tuple

from ..channel.schema import now
from .depth import ENC, encode_png16
from .protocol import encode_frame
from .video import Adapter, CameraHub, VideoRequest, encode_jpeg

log = logging.getLogger("telemoma.remote")

MAX_BUFFERED_BYTES = 96 * 1024
POLL_S = 0.004  # more than this still unsent: the link is behind, drop the frame


class LinkStreams:
    def __init__(self, hub: Optional[CameraHub]) -> None:
        self.hub = hub
        self._tasks: Dict[Tuple[int, str], Any] = {}
        self._adapters: Dict[Tuple[int, str], Adapter] = {}
        self._pool: Optional[ThreadPoolExecutor] = None

    def names(self) -> List[str]:
        return self.hub.names if self.hub is not None else []

    def request(self, key: int, ws: Any, msg: Dict[str, Any]) -> None:
        """A client's video message (on the server loop); ProtocolError for bad settings."""
        req = VideoRequest.parse(msg)
        if self.hub is None or req.camera not in self.hub.names:
            from .protocol import ProtocolError

            raise ProtocolError(f"no camera {req.camera!r}; this robot has: {', '.join(self.names()) or 'none'}")
        k = (key, req.camera)
        old = self._tasks.pop(k, None)
        if old is not None:
            old.cancel()
        if req.fps <= 0:
            self._adapters.pop(k, None)
            return
        prev = self._adapters.get(k)
        adapter = prev.with_request(req) if prev is not None else Adapter(req)
        self._adapters[k] = adapter
        self._tasks[k] = asyncio.ensure_future(self._run(ws, adapter))

    def close(self, key: int) -> None:
        for k in [k for k in self._tasks if k[0] == key]:
            self._tasks.pop(k).cancel()
            self._adapters.pop(k, None)

    async def _run(self, ws: Any, a: Adapter) -> None:
        assert self.hub is not None
        if self._pool is None:
            from ..realtime import normal

            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="jpeg", initializer=normal)
        loop = asyncio.get_event_loop()
        period = 1.0 / a.req.fps
        last_sent = -1e9
        last_seq = -1
        transport = getattr(ws, "transport", None)
        while True:
            # a new frame goes out as soon as it is there (no waiting for a fixed send tick), but at most
            # fps frames per second
            await asyncio.sleep(POLL_S)
            f = self.hub.latest(a.req.camera)
            if f is None or f.seq == last_seq or loop.time() - last_sent < 0.75 * period:
                continue
            if transport is not None and transport.get_write_buffer_size() > MAX_BUFFERED_BYTES:
                last_seq = f.seq  # this frame is dropped (once), the next one may fit
                a.on_drop()
                continue
            a.lossless = f.depth
            w, h = a.size()
            try:
                if f.depth:
                    jpeg = await loop.run_in_executor(self._pool, encode_png16, f.rgb, w, h)
                else:
                    jpeg = await loop.run_in_executor(self._pool, encode_jpeg, f.rgb, w, h, a.quality)
            except Exception as exc:  # a bad frame from the camera must not end the stream
                log.warning("camera %s: cannot encode a frame: %s", a.req.camera, exc)
                continue
            header = {"camera": a.req.camera, "seq": f.seq, "t": f.stamp, "w": w, "h": h, "q": a.quality,
                      "sent": now(), "dropped": a.dropped, "enc": ENC if f.depth else "jpeg"}
            if f.depth:
                header.update(unit="mm", q=None)
            try:
                await ws.send(encode_frame(header, jpeg))
            except Exception:
                return
            last_seq = f.seq
            last_sent = loop.time()
            a.on_sent()
