"""An actionlib ActionServer whose status array goes out at a bounded rate, off the caller's thread.

actionlib's Python server republishes the whole status list on every goal transition, and the list
keeps each finished goal for `status_list_timeout` (5 s): at 100 goals/s that is ~500 entries built,
pruned (one rospy.Time.now() per entry) and serialised twice per goal, under the server lock, on the
thread that made the transition. The simulator's tick thread stalled on it (joint_states at 12 Hz).
Here a transition only marks the status dirty; the context's action thread publishes it at most
every STATUS_PERIOD_S. Goal handling, cancel rules, results and feedback are actionlib's own, and a
result is still published at once, before the status that reports the goal finished.
"""

import threading
from typing import Optional

import rospy

from ..rosnode import shutting_down

STATUS_PERIOD_S = 0.02  # a transition is visible on <ns>/status within 20 ms


def _server_class():
    import actionlib
    from actionlib_msgs.msg import GoalStatus, GoalStatusArray

    class BatchedStatusActionServer(actionlib.ActionServer):
        def __init__(self, ns: str, action_spec, goal_cb, cancel_cb) -> None:
            self._dirty = threading.Event()
            self._last_flush = 0.0
            super().__init__(ns, action_spec, goal_cb, cancel_cb, auto_start=False)

        def publish_status(self) -> None:  # called by actionlib, its lock held: O(1)
            self._dirty.set()

        def flush_status(self, now: float, force: bool = False) -> bool:
            """Publish the status array if it changed and STATUS_PERIOD_S has passed (`now` monotonic)."""
            if not self._dirty.is_set() or (not force and now - self._last_flush < STATUS_PERIOD_S):
                return False
            if not self.started or self.status_pub is None:
                return False
            msg = GoalStatusArray()
            with self.lock:
                self._dirty.clear()
                self._last_flush = now
                stamp = rospy.Time.now()
                keep = []
                for st in self.status_list:
                    t = st.handle_destruction_time
                    if t.secs == 0 and t.nsecs == 0 or t + self.status_list_timeout >= stamp:
                        keep.append(st)
                self.status_list[:] = keep
                # copies: the latched message must not change when actionlib mutates a status later
                msg.status_list = [GoalStatus(goal_id=st.status.goal_id, status=st.status.status,
                                              text=st.status.text) for st in keep]
            msg.header.stamp = stamp
            if not shutting_down():
                self.status_pub.publish(msg)
            return True

    return BatchedStatusActionServer


_CLASS: Optional[type] = None


def batched_action_server(ns: str, action_spec, goal_cb, cancel_cb):
    """A started-later (call .start()) action server on `ns`; register it with SimContext.add_server."""
    global _CLASS
    if _CLASS is None:
        _CLASS = _server_class()
    return _CLASS(ns, action_spec, goal_cb, cancel_cb)
