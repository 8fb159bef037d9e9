"""A rospy publisher whose publish() never blocks the control thread on a subscriber.

rospy's `queue_size=None` publisher writes with a blocking `sendall` on the caller's thread, so one
subscriber that stops reading (a node behind a congested link, a stopped `rostopic echo`) freezes
the caller once its socket buffer is full. This wrapper serialises each message once and offers it
to every connection with a non-blocking send: a connection that cannot take all of it keeps the
rest (one message at most: framing stays intact) and is skipped for new messages until it has
drained. A connection stalled for longer than `report_after_s` is reported (one warning per stall,
one info when it reads again); the other subscribers are unaffected. Each connection's kernel send
buffer is bounded (`SNDBUF`) so a slow reader never sees seconds-old commands.

It uses rospy's publisher internals (the topic's connection list, serialize_message) of Debian's
ros_comm; registration, the handshake and connection bookkeeping remain rospy's.
"""

import errno
import logging
import socket
import struct
from io import BytesIO
from typing import Any, Dict, List, Tuple

from .. import clock as _clock

log = logging.getLogger("telemoma.robot.publish")

SNDBUF = 32 * 1024
_U32 = struct.Struct("<I")


class _Conn:
    __slots__ = ("pending", "since", "skipped", "reported")

    def __init__(self) -> None:
        self.pending = b""
        self.since = 0.0  # when the current stall began
        self.skipped = 0
        self.reported = False


class NonBlockingPublisher:
    def __init__(self, pub: Any, clock: Any = None, report_after_s: float = 1.0) -> None:
        from rospy.msg import serialize_message

        self._pub = pub
        self._impl = pub.impl
        self._serialize = serialize_message
        self.clock = _clock.resolve(clock)
        self.report_after_s = report_after_s
        self._buf = BytesIO()
        # keyed by the connection itself, not id(): a closed connection's id may be reused by a new one,
        # which must not inherit its unsent bytes
        self._conns: Dict[Any, _Conn] = {}
        # rospy replaces the topic's connection list on every change (copy on write): the sockets and
        # states are looked up again only when the list object changes, not per message
        self._list: Any = None
        self._live: List[Tuple[Any, Any, _Conn]] = []
        self.skipped = 0  # messages not offered to a stalled connection
        self.stalls = 0  # stall episodes reported

    @property
    def name(self) -> str:
        return self._pub.name

    def get_num_connections(self) -> int:
        return self._pub.get_num_connections()

    def unregister(self) -> None:
        self._pub.unregister()

    def publish(self, msg: Any) -> None:
        impl = self._impl
        if impl.closed or not impl.connections:
            return
        b = self._buf
        b.seek(0)
        b.truncate(0)
        impl.seq += 1
        self._serialize(b, impl.seq, msg)
        self._send(b.getvalue())

    def publish_raw(self, payload: bytearray, header: bool = True) -> None:
        """Publish an already serialised message (of a type with a header: its seq is at offset 0)."""
        impl = self._impl
        if impl.closed or not impl.connections:
            return
        impl.seq += 1
        if header:
            _U32.pack_into(payload, 0, impl.seq)
        self._send(_U32.pack(len(payload)) + payload)

    def _send(self, data: bytes) -> None:
        conns = self._impl.connections
        if conns is not self._list:
            self._sync(conns)
        dead: List[Any] = []
        for c, sock, st in self._live:
            if not self._offer(c, sock, st, data):
                dead.append(c)
        if dead:
            self._forget(dead)

    def _sync(self, conns: List[Any]) -> None:
        """Sockets and states for a new connection list; a new connection gets the bounded buffer."""
        live = []
        for c in conns:
            st = self._conns.get(c)
            sock = getattr(c, "socket", None)
            if st is None:
                st = self._conns[c] = _Conn()
                if sock is not None:
                    try:
                        sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, SNDBUF)
                    except OSError:
                        pass
            live.append((c, sock, st))
        current = set(conns)
        for k in [k for k in self._conns if k not in current]:
            del self._conns[k]
        self._list, self._live = conns, live

    def _offer(self, c: Any, sock: Any, st: _Conn, data: bytes) -> bool:
        """Send `data` to `c` without blocking; False if the connection is gone."""
        if sock is None or getattr(c, "done", False):
            return False
        try:
            if st.pending:
                n = sock.send(st.pending, socket.MSG_DONTWAIT)
                st.pending = st.pending[n:]
                if st.pending:
                    self._stalled(c, st)
                    return True
                self._resumed(c, st)
            n = sock.send(data, socket.MSG_DONTWAIT)
            if n < len(data):
                st.pending = data[n:]
                st.since = self.clock.now()
        except (BlockingIOError, InterruptedError):
            if st.pending:
                self._stalled(c, st)
            else:
                st.pending, st.since = data, self.clock.now()
        except OSError as exc:
            if exc.errno not in (errno.EPIPE, errno.ECONNRESET, errno.EBADF, errno.ENOTCONN):
                log.warning("%s: dropping the connection to %s: %s", self.name, _peer(c), exc)
            return False
        return True

    def _stalled(self, c: Any, st: _Conn) -> None:
        st.skipped += 1
        self.skipped += 1
        if not st.reported and self.clock.now() - st.since >= self.report_after_s:
            st.reported = True
            self.stalls += 1
            log.warning("%s: subscriber %s has not read for %.1f s; its messages are skipped (the control "
                        "loop does not wait for it, the other subscribers are unaffected)", self.name, _peer(c),
                        self.clock.now() - st.since)

    def _resumed(self, c: Any, st: _Conn) -> None:
        if st.reported:
            log.info("%s: subscriber %s reads again after %d skipped messages", self.name, _peer(c), st.skipped)
        st.skipped, st.reported = 0, False

    def _forget(self, dead: List[Any]) -> None:
        for c in dead:
            try:
                c.close()
            except Exception:
                log.debug("closing %s failed", _peer(c), exc_info=True)
            try:
                self._impl.remove_connection(c)
            except Exception:
                log.debug("removing %s failed", _peer(c), exc_info=True)
            self._conns.pop(c, None)
        # remove_connection gave the topic a new list (synced at the next send); until then the dead
        # ones are not offered anything
        self._live = [e for e in self._live if e[0] not in dead]


def _peer(c: Any) -> str:
    return str(getattr(c, "endpoint_id", None) or getattr(c, "callerid_pub", None) or "?")
