"""Who may open a connection to the page server, decided at accept time, before any TLS work.

The listening socket is a socket subclass whose accept() admits a connection only while the peer's
address has fewer than `per_address` open connections and the server fewer than `total`; any other is
closed at once (a TCP reset costs nothing, a TLS handshake costs ~0.5 MB). Each admitted socket counts
itself out when the transport closes it. Refusals are logged at most once per address per minute.
When the process runs out of file descriptors, a reserved one is released to accept and drop the
pending connection, so the accept loop neither spins nor logs a traceback per attempt.

asyncio's event loop calls `accept()` on the listening socket it is given (create_server(sock=...)),
which is all this relies on.
"""

import errno
import logging
import os
import socket
import threading
import time
from dataclasses import dataclass, field
from typing import Callable, Dict, Optional, Tuple

log = logging.getLogger("telemoma.web")

REFUSAL_LOG_PERIOD_S = 60.0
_NO_FDS = (errno.EMFILE, errno.ENFILE, errno.ENOBUFS, errno.ENOMEM)


@dataclass
class Admission:
    """Connection caps and their bookkeeping (shared between the accept path and closing sockets)."""

    per_address: int = 8
    total: int = 32
    clock: Callable[[], float] = time.monotonic
    open_by_address: Dict[str, int] = field(default_factory=dict)
    refused: int = 0
    admitted: int = 0
    _last_logged: Dict[str, float] = field(default_factory=dict)
    _lock: threading.Lock = field(default_factory=threading.Lock)

    @property
    def open_total(self) -> int:
        return sum(self.open_by_address.values())

    def admit(self, address: str) -> bool:
        with self._lock:
            here = self.open_by_address.get(address, 0)
            if here >= self.per_address:
                why = f"{here} connections from this address already (limit {self.per_address})"
            elif self.open_total >= self.total:
                why = f"{self.total} connections open (the server's limit)"
            else:
                self.open_by_address[address] = here + 1
                self.admitted += 1
                return True
            self.refused += 1
        self.note_refusal(address, why)
        return False

    def release(self, address: str) -> None:
        with self._lock:
            n = self.open_by_address.get(address, 0) - 1
            if n > 0:
                self.open_by_address[address] = n
            else:
                self.open_by_address.pop(address, None)

    def should_log(self, address: str, kind: str) -> bool:
        """True at most once per address and kind of refusal per minute (an attack must not flood the log)."""
        t = self.clock()
        key = f"{kind} {address}"
        with self._lock:
            last = self._last_logged.get(key)
            if last is not None and t - last < REFUSAL_LOG_PERIOD_S:
                return False
            self._last_logged[key] = t
            if len(self._last_logged) > 4096:  # many addresses: forget those logged long ago
                self._last_logged = {a: s for a, s in self._last_logged.items() if t - s < REFUSAL_LOG_PERIOD_S}
        return True

    def note_refusal(self, address: str, why: str) -> None:
        """Log a connection refused at accept time (rate-limited per address)."""
        if self.should_log(address, "tcp"):
            log.warning("refusing connections from %s: %s (logged once a minute per address; %d refused so far)",
                        address, why, self.refused)


class _AdmittedSocket(socket.socket):
    """An accepted connection that gives its slot back when closed (once)."""

    def _track(self, admission: Admission, address: str) -> None:
        self._admission: Optional[Admission] = admission
        self._address = address

    def close(self) -> None:
        adm = getattr(self, "_admission", None)
        if adm is not None:
            self._admission = None
            adm.release(self._address)
        super().close()

    def detach(self) -> int:
        adm = getattr(self, "_admission", None)
        if adm is not None:
            self._admission = None
            adm.release(self._address)
        return super().detach()


class CappedListener(socket.socket):
    """A listening socket whose accept() applies an Admission."""

    def setup(self, admission: Admission) -> None:
        self.admission = admission
        self._spare: Optional[int] = os.open(os.devnull, os.O_RDONLY)

    def accept(self) -> Tuple[socket.socket, object]:  # type: ignore[override]
        while True:
            try:
                fd, addr = self._accept()  # type: ignore[attr-defined]
            except OSError as exc:
                if exc.errno not in _NO_FDS or self._spare is None:
                    raise
                self._drop_one(exc)
                raise BlockingIOError(errno.EAGAIN, "dropped a connection: out of file descriptors") from None
            host = str(addr[0]) if isinstance(addr, tuple) else str(addr)
            if not self.admission.admit(host):
                os.close(fd)  # refused before any TLS work
                continue
            sock = _AdmittedSocket(self.family, self.type, self.proto, fileno=fd)
            sock._track(self.admission, host)
            return sock, addr

    def _drop_one(self, exc: OSError) -> None:
        """Out of file descriptors: free the spare one, accept and close the pending connection, re-reserve."""
        assert self._spare is not None
        os.close(self._spare)
        self._spare = None
        try:
            fd, addr = self._accept()  # type: ignore[attr-defined]
            os.close(fd)
            self.admission.refused += 1
            self.admission.note_refusal(str(addr[0]) if isinstance(addr, tuple) else "?",
                                        f"this process is out of file descriptors ({exc.strerror})")
        except OSError:
            pass
        finally:
            try:
                self._spare = os.open(os.devnull, os.O_RDONLY)
            except OSError:
                self._spare = None

    def close(self) -> None:
        if getattr(self, "_spare", None) is not None:
            os.close(self._spare)  # type: ignore[arg-type]
            self._spare = None
        super().close()


def listen(host: str, port: int, admission: Admission, backlog: int = 128) -> CappedListener:
    """A bound, listening, non-blocking CappedListener for (host, port); OSError if it cannot bind."""
    infos = socket.getaddrinfo(host or None, port, socket.AF_UNSPEC, socket.SOCK_STREAM, 0, socket.AI_PASSIVE)
    family, kind, proto, _, addr = infos[0]
    sock = CappedListener(family, kind, proto)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        if family == socket.AF_INET6 and host in ("::", ""):
            sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 0)
        sock.bind(addr)
        sock.listen(backlog)
        sock.setblocking(False)
        sock.setup(admission)
    except OSError:
        sock.close()
        raise
    return sock
