"""The control process's side of the recorder process (`child`): a bounded queue and a pipe.

Producers (the control loop's tick, device threads) `submit` small records; that never waits: a
full queue (`maxsize` records) drops the record and counts it (logged once a second by the sender
thread, named in the episode's metadata). The sender thread pickles what is queued in batches and
writes it to the pipe (a blocking write releases the GIL; when the recorder falls behind, the queue
fills and drops, the loop never waits). The reader thread logs what the recorder process logs, takes
its drop counts and write errors, and hands each closed episode's metadata to its callback.
"""

import collections
import logging
import os
import pickle
import socket
import subprocess
import sys
import threading
import time
from typing import Any, Callable, Deque, Dict, List, Optional, Tuple

from ..errors import TelemomaError
from .writer import WriterStats

log = logging.getLogger("telemoma.record")
SEND_POLL_S = 0.02  # the sender's idle wait (few wake-ups: 50 a second; a record waits at most this long)
MAX_BATCH = 256

Closed = Callable[[Optional[str], Optional[Dict[str, Any]], int], None]  # (final path, metadata, ticks)


class RecorderStartError(TelemomaError, RuntimeError):
    """The recorder process did not start; the message says why."""


class ProcLink:
    def __init__(self, maxsize: int = 4000, flush_s: float = 0.5) -> None:
        self.maxsize = maxsize
        self.flush_s = flush_s
        self.error: Optional[str] = None
        self.stats = WriterStats()  # stats.dropped: this process's drops + the recorder process's
        self.local_dropped: Dict[str, int] = {}
        self._child_dropped: Dict[str, int] = {}
        self._q: Deque[Tuple[Any, ...]] = collections.deque()
        self._lock = threading.Lock()
        self._closes: Dict[int, Closed] = {}
        self._seq = 0
        self._stopping = False
        self._proc: Optional[subprocess.Popen] = None  # type: ignore[type-arg]
        self._conn: Any = None
        self._threads: List[threading.Thread] = []
        self.pid = 0

    # ------------------------------------------------------------------ lifecycle (not the loop's thread)
    def start(self, subscriptions: List[Tuple[str, str, str]], ros: bool, timeout: float = 60.0) -> None:
        """Start the recorder process and wait until it has its bag writer and subscriptions."""
        from multiprocessing.connection import Connection

        ours, theirs = socket.socketpair()
        for s in (ours, theirs):  # (a socket.setdefaulttimeout() elsewhere would make them non-blocking)
            s.setblocking(True)
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
        cmd = [sys.executable, "-m", "telemoma.record.child", str(theirs.fileno())]
        self._proc = subprocess.Popen(cmd, pass_fds=(theirs.fileno(),), env=env, stdin=subprocess.DEVNULL)
        theirs.close()
        self._conn = Connection(ours.detach())
        cfg = {"subscriptions": subscriptions, "ros": ros, "queue_size": self.maxsize, "flush_s": self.flush_s}
        self._conn.send_bytes(pickle.dumps(cfg, protocol=pickle.HIGHEST_PROTOCOL))
        deadline = time.monotonic() + timeout
        while not self._conn.poll(0.2):
            if self._proc.poll() is not None or time.monotonic() > deadline:
                self._proc.kill()
                raise RecorderStartError(f"the recorder process did not start (exit code {self._proc.poll()}); "
                                         "its error is above")
        msg = pickle.loads(self._conn.recv_bytes())
        if msg[0] != "ready":
            self._proc.wait(10)
            raise RecorderStartError(f"the recorder process could not start: {msg[1]}")
        self.pid = int(msg[1])
        for fn, name in ((self._send_loop, "telemoma-record-send"), (self._read_loop, "telemoma-record-read")):
            t = threading.Thread(target=fn, name=name, daemon=True)
            t.start()
            self._threads.append(t)

    def stop(self, timeout: float = 60.0) -> None:
        """Finish: the recorder writes what is queued, closes the open bag and exits."""
        if self._proc is None:
            return
        self._stopping = True
        if not self._threads:  # start() failed: the process is already gone or killed
            self._proc.wait(10)
            return
        self._q.append(("stop",))
        self._threads[0].join(timeout)
        try:
            self._proc.wait(timeout)
        except subprocess.TimeoutExpired:
            log.error("the recorder process did not finish within %.0f s: killed (`telemoma record repair` "
                      "the unfinished bag)", timeout)
            self._proc.kill()
            self._proc.wait(10)
        self._threads[1].join(5.0)
        self._conn.close()

    # ------------------------------------------------------------------ producers (any thread)
    def submit(self, topic: str, record: Tuple[Any, ...]) -> bool:
        """Queue one record; never blocks. False (and counted) when full or stopped by an error."""
        if self.error is not None:
            return False
        if len(self._q) >= self.maxsize:
            with self._lock:
                self.local_dropped[topic] = self.local_dropped.get(topic, 0) + 1
                self.stats.dropped[topic] = self.stats.dropped.get(topic, 0) + 1
            return False
        self._q.append(record)
        return True

    def control(self, op: Tuple[Any, ...], done: Optional[Closed] = None) -> bool:
        """Queue an open or a close (never dropped: not counted against `maxsize`)."""
        if self.error is not None or self._stopping:
            return False
        if op[0] == "close":
            with self._lock:
                self._seq += 1
                seq = self._seq
                if done is not None:
                    self._closes[seq] = done
            op = ("close", seq) + op[1:]
        self._q.append(op)
        return True

    @property
    def backlog(self) -> int:
        return len(self._q)

    # ------------------------------------------------------------------ threads
    def _fail(self, text: str) -> None:
        if self.error is None:
            self.error = text
            log.error("RECORDING STOPPED: %s. The session goes on without recording; `telemoma record repair` "
                      "the unfinished bag.", text)

    def _pickle(self, batch: List[Tuple[Any, ...]]) -> bytes:
        try:
            return pickle.dumps(batch, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception:  # noqa: BLE001 - one unpicklable record: drop it (counted, logged), keep the rest
            keep = []
            for rec in batch:
                try:
                    pickle.dumps(rec, protocol=pickle.HIGHEST_PROTOCOL)
                    keep.append(rec)
                except Exception as exc:  # noqa: BLE001
                    log.warning("recorder: cannot send a %r record (%s): dropped", rec[0], exc)
                    with self._lock:
                        self.local_dropped[str(rec[0])] = self.local_dropped.get(str(rec[0]), 0) + 1
            return pickle.dumps(keep, protocol=pickle.HIGHEST_PROTOCOL)

    def _send_loop(self) -> None:
        logged: Dict[str, int] = {}
        next_log = time.monotonic() + 1.0
        while True:
            if not self._q:
                time.sleep(SEND_POLL_S)
            batch = []
            while self._q and len(batch) < MAX_BATCH:
                batch.append(self._q.popleft())
            if batch:
                try:
                    self._conn.send_bytes(self._pickle(batch))
                except OSError as exc:
                    self._fail(f"the recorder process is gone ({exc})")
                    return
                if batch[-1][0] == "stop":
                    return
            now = time.monotonic()
            if now >= next_log:
                next_log = now + 1.0
                if self.local_dropped != logged:
                    logged = dict(self.local_dropped)
                    log.warning("recorder: dropped %d records so far (queue full): %s", sum(logged.values()), logged)

    def _read_loop(self) -> None:
        while True:
            try:
                msg = pickle.loads(self._conn.recv_bytes())
            except (EOFError, OSError) as exc:
                log.debug("recorder link closed: %r", exc)
                break
            kind = msg[0]
            if kind == "log":
                logging.getLogger(msg[2]).log(msg[1], "%s", msg[3])
            elif kind == "error":
                self.error = self.error or msg[1]  # the recorder logged it (RECORDING STOPPED) once
            elif kind == "dropped":
                with self._lock:
                    new = {k: v - self._child_dropped.get(k, 0) for k, v in msg[1].items()}
                    self._child_dropped = dict(msg[1])
                    for k, v in new.items():
                        self.stats.dropped[k] = self.stats.dropped.get(k, 0) + v
                log.warning("recorder process: dropped %d messages so far (its queue full): %s",
                            sum(msg[1].values()), msg[1])
            elif kind == "closed":
                with self._lock:
                    cb = self._closes.pop(msg[1], None)
                if cb is not None:
                    cb(msg[2], msg[3], msg[4])
            elif kind == "bye":
                break
        if not self._stopping:
            code = self._proc.poll() if self._proc is not None else None
            self._fail(f"the recorder process exited unexpectedly (exit code {code})")
