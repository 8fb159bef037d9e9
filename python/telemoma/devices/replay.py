"""Play a recorded raw device stream (a ROS 1 bag) into a device's parser as if it were live.

A device configured with `source: bag` and `bag: PATH` is not opened; instead its `RAW_TOPICS`
(under the namespace `topic_prefix`, default `/telemoma/raw/<kind>`) are read from the bag and
handed to `handle_raw` at the recorded pace (scaled by `rate`), stamped with the channel clock at
delivery time, so staleness and rate handling behave as in a live session. Only the device's raw
topics are read, each checked against the installed message type and md5 (a bag is data, never code).
"""

import logging
import threading
import time
from typing import Any, List, Mapping, Optional, Tuple

from ..bags import BagError, read_typed
from ..clock import now
from .base import Device, DeviceError

log = logging.getLogger("telemoma.replay")


def default_prefix(kind: str) -> str:
    return f"/telemoma/raw/{kind}"


def read_bag(path: str, topics: Mapping[str, str]) -> List[Tuple[str, Any, float]]:
    """(topic, message, bag time in s) for `topics` (topic -> 'pkg/Type'), in time order.

    The bag is data (bags.read_typed): only these topics are read, each must be recorded with the
    installed type and md5, and the installed message class decodes it; nothing in the file runs."""
    try:
        out = read_typed(path, topics)
    except BagError as exc:
        raise DeviceError(f"recorded stream: {exc}") from exc
    if not out:
        raise DeviceError(f"recorded stream {path!r} has none of the topics {sorted(topics)}")
    return out


class BagReplayer:
    """Feeds one device from a bag in a background thread."""

    def __init__(self, device: Device, path: str, prefix: Optional[str] = None, rate: float = 1.0,
                 loop: bool = False) -> None:
        if not device.RAW_TOPICS:
            raise DeviceError(f"device type {device.kind!r} has no recordable raw stream")
        if not rate > 0:
            raise DeviceError(f"replay rate must be > 0, got {rate}")
        self.device = device
        self.prefix = (prefix or default_prefix(device.kind)).rstrip("/")
        self.rate = float(rate)
        self.loop = loop
        topics = {f"{self.prefix}/{t}": ty for t, ty in device.RAW_TOPICS.items()}
        self.messages = read_bag(path, topics)
        self.path = path
        self.duration = (self.messages[-1][2] - self.messages[0][2]) / self.rate
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None
        self.finished = threading.Event()
        self.delivered = 0

    def schedule(self, clock: Any) -> None:
        """Offline replay: deliver every message on `clock` (a clock.VirtualClock) at its recorded
        time after now, scaled by `rate`, instead of from a thread."""
        cut = len(self.prefix) + 1
        t0, t0_bag = clock.now(), self.messages[0][2]

        def deliver(topic: str, msg: Any) -> None:
            try:
                self.device.handle_raw(topic[cut:], msg, clock.now())
            except Exception:  # one bad recorded message must not end the replay
                log.exception("device %s rejected a recorded %s message", self.device.name, topic)
            self.delivered += 1

        for topic, msg, tb in self.messages:
            clock.call_at(t0 + (tb - t0_bag) / self.rate, lambda topic=topic, msg=msg: deliver(topic, msg))

    def start(self) -> None:
        log.info("replaying %d messages (%.1f s) from %s into %s", len(self.messages), self.duration,
                 self.path, self.device.name)
        self._thread = threading.Thread(target=self._run, name=f"replay-{self.device.name}", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)

    def _run(self) -> None:
        cut = len(self.prefix) + 1
        try:
            while not self._stop.is_set():
                t0_bag = self.messages[0][2]
                t0 = time.monotonic()
                for topic, msg, tb in self.messages:
                    due = t0 + (tb - t0_bag) / self.rate
                    delay = due - time.monotonic()
                    if delay > 0 and self._stop.wait(delay):
                        return
                    try:
                        self.device.handle_raw(topic[cut:], msg, now())
                    except Exception:  # one bad recorded message must not end the session
                        log.exception("device %s rejected a recorded %s message", self.device.name, topic)
                    self.delivered += 1
                if not self.loop:
                    return
        finally:
            self.finished.set()


def start_device(device: Device) -> Optional[BagReplayer]:
    """Start a device from its live source, or from a bag when its params say `source: bag`."""
    source = device.params.get("source", "live")
    if source == "live":
        device.start()
        return None
    if source != "bag":
        raise DeviceError(f"device {device.name}: source must be 'live' or 'bag', got {source!r}")
    path = device.params.get("bag")
    if not path:
        raise DeviceError(f"device {device.name}: source 'bag' needs a 'bag' path")
    replayer = BagReplayer(device, str(path), device.params.get("topic_prefix"),
                           float(device.params.get("rate", 1.0)), bool(device.params.get("loop", False)))
    replayer.start()
    return replayer
