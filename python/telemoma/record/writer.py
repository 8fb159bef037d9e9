"""The bag-writer thread: everything recorded goes through one bounded queue to one open bag.

Producers (the control loop, device threads, ROS callbacks) call `submit`, which never waits: a full
queue drops the item and counts it. The writer thread serialises messages, writes them with Debian's
`rosbag` (a maintained writer; chunks + index) and, every `flush_s`, closes the open chunk and flushes
the file, so a killed process loses at most the last `flush_s` of data (`repair` reindexes the rest).
A write error (full disk, removed directory) stops recording with one clear message; producers then
drop at once and the session itself goes on.
"""

import logging
import os
import queue
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Optional, Tuple

log = logging.getLogger("telemoma.record")

Payload = Any  # a genpy message, a raw tuple (type, bytes, md5, pytype), or an object whose messages()
# returns [(topic, message)] (one control tick, converted on the writer thread)


@dataclass
class TopicCount:
    messages: int = 0
    first: float = 0.0
    last: float = 0.0
    bytes: int = 0


@dataclass
class Open:
    path: str


@dataclass
class Close:
    final_path: Optional[str]  # None: discard the episode (delete the file)
    last: Callable[[Dict[str, TopicCount]], Any]  # counts -> the final Episode message (or None)
    done: Optional[Callable[[Optional[str]], None]] = None  # called with the final path (None: none)


@dataclass
class Item:
    topic: str
    payload: Payload
    t_wall: float
    raw: bool = False
    header: Optional[Dict[str, str]] = None  # connection header for raw messages


@dataclass
class WriterStats:
    counts: Dict[str, TopicCount] = field(default_factory=dict)
    dropped: Dict[str, int] = field(default_factory=dict)
    bytes_written: int = 0


class BagWriter:
    def __init__(self, maxsize: int = 4000, flush_s: float = 0.5,
                 on_error: Optional[Callable[[str], None]] = None) -> None:
        self.on_error = on_error  # told the error once (the recorder process reports it to the loop's)
        self._q: queue.Queue[Any] = queue.Queue(maxsize=maxsize)
        self.flush_s = flush_s
        self.error: Optional[str] = None
        self.stats = WriterStats()
        self._bag: Any = None
        self._path: Optional[str] = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="telemoma-recorder", daemon=True)
        self._lock = threading.Lock()
        self.items_written = 0

    def start(self) -> None:
        self._thread.start()

    # ------------------------------------------------------------------ producers (any thread)
    def submit(self, item: Item) -> bool:
        """Queue one message; never blocks. False (and counted) when full or stopped by an error."""
        if self.error is not None:
            return False
        try:
            self._q.put_nowait(item)
            return True
        except queue.Full:
            with self._lock:
                self.stats.dropped[item.topic] = self.stats.dropped.get(item.topic, 0) + 1
            return False

    def control(self, op: Any, timeout: float = 2.0) -> bool:
        """Queue an open/close (waits up to `timeout` for room: never called from the control loop)."""
        if self.error is not None:
            return False
        try:
            self._q.put(op, timeout=timeout)
            return True
        except queue.Full:
            return False

    def stop(self, timeout: float = 10.0) -> None:
        self._stop.set()
        self._thread.join(timeout)

    @property
    def backlog(self) -> int:
        return self._q.qsize()

    # ------------------------------------------------------------------ writer thread
    def _fail(self, what: str, exc: BaseException) -> None:
        if self.error is None:
            self.error = f"{what}: {exc}"
            log.error("RECORDING STOPPED: %s. The session goes on without recording; free space or fix the "
                      "directory, then `telemoma record repair` the unfinished bag.", self.error)
            if self.on_error is not None:
                self.on_error(self.error)
        bag, self._bag = self._bag, None
        if bag is not None:
            try:
                bag._file.close()  # the index cannot be written either; repair reindexes the chunks
            except Exception:  # noqa: BLE001 - the bag is being abandoned
                pass
        while True:  # release the memory held by queued items
            try:
                self._q.get_nowait()
            except queue.Empty:
                break

    def _run(self) -> None:
        last_flush = time.monotonic()
        while not (self._stop.is_set() and self._q.empty()):
            try:
                item = self._q.get(timeout=self.flush_s / 2)
            except queue.Empty:
                item = None
            if self.error is not None:
                continue
            try:
                if isinstance(item, Item):
                    self._write(item)
                elif isinstance(item, Open):
                    self._open(item)
                elif isinstance(item, Close):
                    self._close(item)
                now = time.monotonic()
                if self._bag is not None and now - last_flush >= self.flush_s:
                    last_flush = now
                    self._flush()
            except Exception as exc:  # noqa: BLE001 - OSError (ENOSPC, EACCES) and rosbag's own errors
                self._fail(f"cannot write {self._path or 'the recording'}", exc)
        if self._bag is not None:
            try:
                self._bag.close()
            except Exception as exc:  # noqa: BLE001
                self._fail(f"cannot close {self._path}", exc)

    def _flush(self) -> None:
        self._bag.flush()
        f = getattr(self._bag, "_file", None)
        if f is not None:
            f.flush()

    def _open(self, op: Open) -> None:
        import rosbag

        if self._bag is not None:
            self._bag.close()
        self._path = op.path
        self.stats.counts = {}
        # chunk_threshold: chunks are written at the latest on every flush anyway
        self._bag = rosbag.Bag(op.path, "w", chunk_threshold=1024 * 1024)

    def _write(self, item: Item) -> None:
        if self._bag is None:
            return  # between episodes
        import rospy

        payload = item.payload
        t = rospy.Time.from_sec(item.t_wall)
        expand = getattr(payload, "messages", None)
        if expand is not None:  # one control tick: several messages, converted here, off the loop
            for topic, msg in expand():
                self._bag.write(topic, msg, t)
                self._count(topic, item.t_wall, 0)
            return
        if item.raw:
            self._bag.write(item.topic, payload, t, raw=True, connection_header=item.header)
            size = len(payload[1])
        else:
            self._bag.write(item.topic, payload, t, connection_header=item.header)
            size = 0
        self._count(item.topic, item.t_wall, size)

    def _count(self, topic: str, t_wall: float, size: int) -> None:
        c = self.stats.counts.get(topic)
        if c is None:
            c = self.stats.counts[topic] = TopicCount(first=t_wall)
        c.messages += 1
        c.last = t_wall
        c.bytes += size
        self.items_written += 1

    def _close(self, op: Close) -> None:
        bag, path = self._bag, self._path
        self._bag = None
        final: Optional[str] = None
        if bag is not None:
            if op.final_path is not None:
                last = op.last(dict(self.stats.counts))
                if last is not None:
                    topic, msg, t_wall = last
                    import rospy

                    bag.write(topic, msg, rospy.Time.from_sec(t_wall))
            bag.close()
            self.stats.bytes_written += os.path.getsize(path) if path and os.path.exists(path) else 0
            if op.final_path is None:
                os.unlink(path)
            else:
                os.replace(path, op.final_path)
                final = op.final_path
        self._path = None
        if op.done is not None:
            op.done(final)


def raw_tuple(msg_type: str, data: bytes, md5: str, pytype: Any) -> Tuple[str, bytes, str, Any]:
    return (msg_type, data, md5, pytype)
