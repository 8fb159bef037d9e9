"""State readers of the robot interfaces: the newest joint state and odometry, and the watcher that
reports failed action results. They read through a transport (live rospy or the offline bus) and
stamp arrival with the transport's clock."""

import logging
import math
import threading
from typing import Any, Dict, List, Optional, Sequence, Set, Tuple

import numpy as np

from .conversion import odometry_to_arrays
from .graph import Requirement

log = logging.getLogger("telemoma.robot.ros")


def index_or_slice(idx: List[int]) -> Any:
    """Indices into a vector as a slice when they are consecutive (indexing gives a view: no fancy
    indexing on the per-tick path), else as an index array."""
    if idx and idx == list(range(idx[0], idx[0] + len(idx))):
        return slice(idx[0], idx[0] + len(idx))
    return np.array(idx, dtype=int)


def _transport(transport: Any) -> Any:
    if transport is None:
        from .transport import RosTransport

        transport = RosTransport()
    return transport


class JointStateReader:
    """The newest sensor_msgs/JointState, with cached name -> index maps for fast lookups."""

    def __init__(self, topic: str, transport: Any = None) -> None:
        from sensor_msgs.msg import JointState

        self.topic = topic
        self.transport = _transport(transport)
        self._now = self.transport.clock.now
        self._msg = None
        self._arr: Optional[np.ndarray] = None
        self.received = 0.0  # clock time of the newest accepted message (0 = none yet)
        # names -> where they are in _layout: a slice when they are consecutive (a view, no fancy indexing),
        # else an index array; None: absent
        self._maps: Dict[Tuple[str, ...], Any] = {}
        self._layout: Sequence[str] = []  # the name order the maps were made for (a received name list)
        self._layout_of: Any = None  # the message whose names were last compared with it
        self._lock = threading.Lock()
        self._rejected = 0
        self._arr_of: Any = None
        self._all_finite = True  # every position of the message _arr was made from is finite
        self._last: Dict[Tuple[str, ...], Tuple[Any, Optional[np.ndarray]]] = {}  # names -> (message, result)
        self._present: Dict[Tuple[str, ...], Tuple[str, ...]] = {}  # names -> those in _layout
        self._sub = self.transport.subscriber(topic, JointState, self._on_msg)

    def requirement(self) -> Requirement:
        return Requirement("state", self.topic)

    def _on_msg(self, msg) -> None:
        if len(msg.position) != len(msg.name):
            self._rejected += 1
            if self._rejected == 1:
                log.warning("%s: ignoring a JointState with %d names and %d positions", self.topic,
                            len(msg.name), len(msg.position))
            return
        self._msg = msg
        self._arr = None  # the positions as an array: made once per message, on first use
        self.received = self._now()

    def positions(self, names: Tuple[str, ...]) -> Optional[np.ndarray]:
        """Positions of `names` from the newest message (read-only); None if any is absent or non-finite."""
        msg = self._msg
        if msg is None:
            return None
        hit = self._last.get(names)
        if hit is not None and hit[0] is msg:
            return hit[1]  # the same message asked again this tick: the same (read-only) array
        if self._layout_of is not msg:  # (checked here too: most lookups are not the message's first)
            self._sync_layout(msg)
        idx = self._maps.get(names, False)
        if idx is False:
            index = {n: i for i, n in enumerate(self._layout)}
            found = [index.get(n, -1) for n in names]
            idx = self._maps[names] = None if min(found, default=0) < 0 else index_or_slice(found)
        if idx is None:
            return None
        arr = self._arr
        if arr is None or self._arr_of is not msg:
            arr = np.array(msg.position, dtype=float)  # a copy: results may be views into it
            # finiteness once per message (Python floats: cheaper than a numpy reduction per lookup)
            self._arr, self._arr_of, self._all_finite = arr, msg, all(map(math.isfinite, msg.position))
        q = arr[idx]
        if not self._all_finite and not all(map(math.isfinite, q.tolist())):
            q = None
        else:
            q.setflags(write=False)
        self._last[names] = (msg, q)
        return q

    def names(self) -> List[str]:
        msg = self._msg
        return [] if msg is None else list(msg.name)

    def present(self, names: Tuple[str, ...]) -> Tuple[str, ...]:
        """Those of `names` the newest message has, in their order."""
        msg = self._msg
        if msg is None:
            return ()
        if self._layout_of is not msg:
            self._sync_layout(msg)
        hit = self._present.get(names)
        if hit is None:
            have = set(self._layout)
            hit = self._present[names] = tuple(n for n in names if n in have)
        return hit

    def _sync_layout(self, msg: Any) -> None:
        """Publishers keep one name order, but every received message has its own name list: compare
        once per message, and drop the index maps only when the order really changed."""
        if self._layout_of is not msg:
            if msg.name != self._layout:
                self._layout = msg.name
                self._maps.clear()
                self._present.clear()
            self._layout_of = msg

    def close(self) -> None:
        self._sub.unregister()


class OdometryReader:
    """The newest nav_msgs/Odometry as arrays."""

    def __init__(self, topic: str, transport: Any = None) -> None:
        from nav_msgs.msg import Odometry

        self.topic = topic
        self.transport = _transport(transport)
        self._now = self.transport.clock.now
        self.pose: Optional[np.ndarray] = None
        self.velocity = np.zeros(3)
        self._received = 0.0
        self._sub = self.transport.subscriber(topic, Odometry, self._on_msg)

    def requirement(self) -> Requirement:
        return Requirement("state", self.topic)

    def _on_msg(self, msg) -> None:
        pose, vel = odometry_to_arrays(msg)
        if not all(map(math.isfinite, pose.tolist() + vel.tolist())):  # floats: no numpy reductions
            return
        self.pose, self.velocity = pose, vel
        self._received = self._now()

    @property
    def received(self) -> float:
        return self._received

    def close(self) -> None:
        self._sub.unregister()


class ResultWatch:
    """Logs failed action results once per (action, error) so a rejected goal is never silent."""

    def __init__(self, ns: str, result_class: Any, transport: Any) -> None:
        self.ns = ns
        self._seen: Set[Tuple[int, str]] = set()
        self.failures = 0
        self._sub = transport.subscriber(ns + "/result", result_class, self._on_result, queue_size=10)

    def _on_result(self, msg) -> None:
        status = msg.status.status
        code = int(getattr(msg.result, "error_code", 0))
        # 2 PREEMPTED / 8 RECALLED are the normal fate of a goal replaced by the next tick's.
        if status in (2, 8) or (status == 3 and code == 0):
            return
        self.failures += 1
        text = getattr(msg.result, "error_string", "") or msg.status.text
        key = (int(status), text)
        if key not in self._seen:
            self._seen.add(key)
            log.warning("%s rejected or aborted a goal (status %d, error_code %d): %s", self.ns, status, code, text)

    def close(self) -> None:
        self._sub.unregister()
