"""What every simulated controller shares: the joint store, one lock, and deferred actionlib calls.

actionlib calls our goal/cancel callbacks while holding its own lock; to rule out lock-order
deadlocks, code holding `lock` never calls into actionlib directly but hands the call to `defer`, and
the node's loop runs deferred calls with no lock held.
"""

import threading
from collections import deque
from typing import Callable, Deque

import rospy

from .joints import JointStore


class SimContext:
    def __init__(self, store: JointStore) -> None:
        self.store = store
        self.lock = threading.RLock()
        self._deferred: Deque[Callable[[], None]] = deque()

    @staticmethod
    def now() -> float:
        return rospy.get_time()

    def defer(self, fn: Callable[[], None]) -> None:
        self._deferred.append(fn)

    def run_deferred(self) -> None:
        while self._deferred:
            fn = self._deferred.popleft()
            try:
                fn()
            except Exception as exc:  # a failed status update must not stop the simulation
                rospy.logerr("sim: deferred action-server call failed: %s", exc)
