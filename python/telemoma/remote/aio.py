"""Small asyncio helpers of the remote server: sends that never block the caller, closing dead links."""

import asyncio
import logging
from typing import Any, Optional

log = logging.getLogger("telemoma.remote")

def peer_of(conn: Any) -> str:
    a = getattr(conn, "remote_address", None)
    return f"{a[0]}:{a[1]}" if a else "?"


def close_code(exc: Any) -> Optional[int]:
    return getattr(getattr(exc, "rcvd", None), "code", None) or getattr(getattr(exc, "sent", None), "code", None)


async def send(ws: Any, data: Any) -> None:
    try:
        await ws.send(data)
    except Exception:  # the peer is gone; the receive loop handles the close
        pass


MAX_BUFFERED_BYTES = 512 * 1024


def post(ws: Any, data: str) -> None:
    """Send without waiting; dropped when the link is far behind (a dead or choked link)."""
    transport = getattr(ws, "transport", None)
    if transport is not None and transport.get_write_buffer_size() > MAX_BUFFERED_BYTES:
        return
    asyncio.ensure_future(send(ws, data))


async def abort(ws: Any, why: str) -> None:
    try:
        await asyncio.wait_for(ws.close(1011, why), 0.5)
    except Exception:
        pass
    transport = getattr(ws, "transport", None)
    if transport is not None:
        transport.abort()


async def guard(coro: Any, what: str) -> None:
    """A background task whose failure is logged, not lost."""
    try:
        await coro
    except asyncio.CancelledError:
        raise
    except Exception:
        log.exception("remote server: the %s failed", what)
