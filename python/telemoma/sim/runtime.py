"""What every simulated controller shares: the joint store, one lock, and deferred actionlib calls.

actionlib calls our goal/cancel callbacks while holding its own lock; to rule out lock-order
deadlocks, code holding `lock` never calls into actionlib directly but hands the call to `defer`.
Deferred calls and the action servers' status arrays run on one action thread, never on the tick
thread: at 100 goals/s actionlib's bookkeeping would otherwise delay the tick and joint_states.
"""

import threading
import time
from collections import deque
from typing import Callable, Deque, List, Optional

import rospy

from ..clock import Clock, RosClock
from ..rosnode import shutting_down
from .action_server import STATUS_PERIOD_S
from .joints import JointStore


class SimContext:
    def __init__(self, store: JointStore, tick_s: float = 0.01, clock: Optional[Clock] = None) -> None:
        self.store = store
        self.clock: Clock = RosClock() if clock is None else clock  # the integrators' time source
        self.tick_s = tick_s  # the node's integration period
        self.collision: Optional[object] = None  # safe_command check (sim/collision_check.py), or None
        self.lock = threading.RLock()
        self._deferred: Deque[Callable[[], None]] = deque()
        self._servers: List[object] = []
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None

    def now(self) -> float:
        return self.clock.now()

    def due(self, now: float, last: float, period: float) -> bool:
        """A `period` publication is due on the tick nearest its time: a 50 Hz topic on 100 Hz ticks goes
        out every other tick, not every third one whenever a tick comes a little early."""
        return now - last >= period - 0.5 * min(self.tick_s, period)

    def add_server(self, server: object) -> None:
        """An action server from action_server.batched_action_server whose status this context publishes."""
        self._servers.append(server)
        self._wake.set()

    def defer(self, fn: Callable[[], None]) -> None:
        self._deferred.append(fn)
        self._wake.set()

    def run_deferred(self) -> None:
        while self._deferred:
            fn = self._deferred.popleft()
            try:
                fn()
            except Exception as exc:  # a failed status update must not stop the simulation
                rospy.logerr("sim: deferred action-server call failed: %s", exc)

    def flush_status(self, force: bool = False) -> None:
        now = time.monotonic()
        for s in self._servers:
            try:
                s.flush_status(now, force)  # type: ignore[attr-defined]
            except Exception as exc:
                if shutting_down():  # topics close at shutdown: logging it would fail on /rosout too
                    return
                rospy.logerr_throttle(1.0, f"sim: status publish failed: {exc!r}")

    # ---- the action thread ------------------------------------------------------------------------
    def start(self) -> None:
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="sim-actions", daemon=True)
            self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(2.0)
            self._thread = None
        self.run_deferred()
        self.flush_status(force=True)

    def _run(self) -> None:
        while not self._stop.is_set():
            # woken by each deferred call; the timeout lets a held-back status go out on time
            self._wake.wait(STATUS_PERIOD_S / 2)
            self._wake.clear()
            self.run_deferred()
            self.flush_status()
