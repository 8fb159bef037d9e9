"""Velocity command multiplexers in front of the base controller, as on the real robots.

- TwistMux (Tiago, twist_mux): every input has a priority and a timeout; the highest-priority input
  that is fresh and not blocked by a lock is forwarded. Locks (std_msgs/Bool) block inputs at or below
  their priority while true (and fresh, unless their timeout is 0).
- CmdVelMux (Fetch, topic_tools mux): forwards the one selected input; `<name>/select`
  (topic_tools/MuxSelect) switches it, `<name>/selected` (std_msgs/String, latched) reports it.
"""

import math
from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple

import rospy
from geometry_msgs.msg import Twist
from std_msgs.msg import Bool, String

from telemoma.msgs import mux_select_srv

from ..rosnode import shutting_down
from .config import CmdVelMuxConfig, MuxInput, TwistMuxConfig


@dataclass
class _Last:
    stamp: float = -math.inf
    value: bool = False


class TwistMuxSelector:
    """The twist_mux decision, ROS-free: which input (if any) may drive the base now."""

    def __init__(self, topics: Tuple[MuxInput, ...], locks: Tuple[MuxInput, ...]) -> None:
        self.topics = topics
        self.locks = locks
        self.last: Dict[str, _Last] = {t.name: _Last() for t in topics}
        self.lock_state: Dict[str, _Last] = {lk.name: _Last() for lk in locks}

    def _blocked_up_to(self, now: float) -> int:
        prio = -1
        for lk in self.locks:
            st = self.lock_state[lk.name]
            if st.value and (lk.timeout == 0 or now - st.stamp <= lk.timeout):
                prio = max(prio, lk.priority)
        return prio

    def selected(self, now: float) -> Optional[MuxInput]:
        blocked = self._blocked_up_to(now)
        best: Optional[MuxInput] = None
        for t in self.topics:
            if t.priority <= blocked or now - self.last[t.name].stamp > t.timeout:
                continue
            if best is None or t.priority > best.priority:
                best = t
        return best

    def on_input(self, name: str, now: float) -> bool:
        """Record a message on input `name`; True when it is to be forwarded."""
        self.last[name].stamp = now
        sel = self.selected(now)
        return sel is not None and sel.name == name

    def on_lock(self, name: str, value: bool, now: float) -> None:
        st = self.lock_state[name]
        st.stamp, st.value = now, value


class TwistMux:
    def __init__(self, cfg: TwistMuxConfig) -> None:
        self.cfg = cfg
        self.selector = TwistMuxSelector(cfg.topics, cfg.locks)
        self.pub: Optional[rospy.Publisher] = None
        self.subs: List[rospy.Subscriber] = []
        self.exposed: List[str] = []

    def start(self) -> None:
        self.pub = rospy.Publisher(self.cfg.output, Twist, queue_size=1, tcp_nodelay=True)
        for t in self.cfg.topics:
            self.subs.append(rospy.Subscriber(t.topic, Twist, self._on_twist, callback_args=t.name, queue_size=1,
                                              tcp_nodelay=True))
            self.exposed.append(f"sub {t.topic} geometry_msgs/Twist (twist_mux {t.name}, priority {t.priority}, "
                                f"timeout {t.timeout} s)")
        for lk in self.cfg.locks:
            self.subs.append(rospy.Subscriber(lk.topic, Bool, self._on_lock, callback_args=lk.name, queue_size=1))
            self.exposed.append(f"sub {lk.topic} std_msgs/Bool (twist_mux lock, priority {lk.priority})")
        self.exposed.append(f"pub {self.cfg.output} geometry_msgs/Twist (twist_mux output)")

    def _on_twist(self, msg: Twist, name: str) -> None:
        if self.selector.on_input(name, rospy.get_time()) and self.pub is not None:
            _forward(self.pub, msg)

    def _on_lock(self, msg: Bool, name: str) -> None:
        self.selector.on_lock(name, bool(msg.data), rospy.get_time())


def _forward(pub: rospy.Publisher, msg: Twist) -> None:
    """Publish an input on the output; at shutdown the output closes under a late input: drop that one."""
    try:
        pub.publish(msg)
    except rospy.ROSException:
        if not shutting_down():
            raise


class CmdVelMux:
    NONE = "__none"  # topic_tools: select nothing

    def __init__(self, cfg: CmdVelMuxConfig) -> None:
        self.cfg = cfg
        self.selected = cfg.inputs[0]  # topic_tools mux starts on its first input
        self.pub: Optional[rospy.Publisher] = None
        self.selected_pub: Optional[rospy.Publisher] = None
        self.subs: List[rospy.Subscriber] = []
        self.srv: Optional[rospy.Service] = None
        self.exposed: List[str] = []

    def start(self) -> None:
        srv_type = mux_select_srv()
        self.pub = rospy.Publisher(self.cfg.output, Twist, queue_size=1, tcp_nodelay=True)
        self.selected_pub = rospy.Publisher(f"{self.cfg.name}/selected", String, queue_size=1, latch=True)
        self.selected_pub.publish(String(self.selected))
        for topic in self.cfg.inputs:
            self.subs.append(rospy.Subscriber(topic, Twist, self._on_twist, callback_args=topic, queue_size=1,
                                              tcp_nodelay=True))
            self.exposed.append(f"sub {topic} geometry_msgs/Twist (mux {self.cfg.name} input)")
        self.srv = rospy.Service(f"{self.cfg.name}/select", srv_type, self._on_select)
        self.exposed += [f"pub {self.cfg.output} geometry_msgs/Twist (mux output)",
                         f"pub {self.cfg.name}/selected std_msgs/String",
                         f"srv {self.cfg.name}/select topic_tools/MuxSelect"]

    def _on_twist(self, msg: Twist, topic: str) -> None:
        if topic == self.selected and self.pub is not None:
            _forward(self.pub, msg)

    def _on_select(self, req):
        resolved = rospy.resolve_name(req.topic) if req.topic != self.NONE else self.NONE
        if resolved != self.NONE and resolved not in self.cfg.inputs:
            rospy.logwarn(f"{self.cfg.name}: cannot select {req.topic!r}; inputs are {list(self.cfg.inputs)}")
            raise rospy.ServiceException(f"{req.topic} is not an input of {self.cfg.name}")
        prev, self.selected = self.selected, resolved
        if self.selected_pub is not None:
            self.selected_pub.publish(String(self.selected))
        rospy.loginfo(f"{self.cfg.name}: selected {self.selected} (was {prev})")
        return mux_select_srv()._response_class(prev_topic=prev)
