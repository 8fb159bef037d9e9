"""Command writers: joint targets, action goals and twists, each through a transport (live rospy or
the offline bus).

Writers reuse one message object each: the transport serialises inside `publish()`, so mutating
the message afterwards is safe and keeps the 100 Hz hot path free of per-tick message construction.
Action goals are published on `<ns>/goal` directly (what actionlib's client does on the wire):
a new goal every tick replaces the previous one, so no client-side goal bookkeeping is needed.
"""

import itertools
import struct
from typing import Any, Optional, Sequence

import numpy as np

from .base import RobotError
from .conversion import TrajectoryCodec, set_point, trajectory_msg, twist6_to, twist_to
from .graph import Requirement
from .readers import ResultWatch, _transport

_TWIST = struct.Struct("<6d")  # geometry_msgs/Twist on the wire: linear xyz, angular xyz


class _TopicWriter:
    """What every command writer shares: one publisher of a reused message, a send count, and what
    start() waits for (a subscriber on the command topic)."""

    def __init__(self, topic: str, msg_type, transport: Any = None) -> None:
        self.topic = topic
        self.transport = _transport(transport)
        self._pub = self.transport.publisher(topic, msg_type)
        self.sent = 0

    def requirement(self) -> Requirement:
        return Requirement("command", self.topic)

    def connected(self) -> bool:
        return self._pub.get_num_connections() > 0

    def _publish(self) -> None:
        self._pub.publish(self._msg)
        self.sent += 1

    def close(self) -> None:
        self._pub.unregister()


class TrajectoryWriter(_TopicWriter):
    """Joint targets as one-point trajectories on a JointTrajectory command topic."""

    def __init__(self, topic: str, joint_names: Sequence[str], horizon_s: float, transport: Any = None) -> None:
        from trajectory_msgs.msg import JointTrajectory

        super().__init__(topic, JointTrajectory, transport)
        self.joint_names = list(joint_names)
        self.horizon_s = horizon_s
        self._msg = trajectory_msg(joint_names)
        set_point(self._msg, np.zeros(len(self.joint_names)), horizon_s)  # the horizon is fixed: set once
        # Publishers that take serialised bytes skip building and serialising a message every tick.
        self._raw = getattr(self._pub, "publish_raw", None)
        self._codec = TrajectoryCodec(joint_names, horizon_s) if self._raw is not None else None

    def send(self, positions: np.ndarray) -> None:
        if self._raw is not None:
            self._raw(self._codec.encode(positions))
            self.sent += 1
            return
        set_point(self._msg, positions)
        self._publish()


def control_msgs():
    """control_msgs.msg: the installed package, or ours generated at set-up (clear error if not)."""
    from .. import msgs

    try:
        return msgs.control_msgs()
    except ImportError as exc:
        raise RobotError(str(exc)) from exc


class _ActionGoalWriter(_TopicWriter):
    """Goals published straight on an action's goal topic (no client-side state machine to slow the
    tick), each with a fresh goal id; failed results are logged once."""

    def __init__(self, ns: str, goal_type, result_type: str, transport: Any = None) -> None:
        super().__init__(ns + "/goal", goal_type, transport)
        self.ns = ns
        self._prefix = self.transport.node_name()
        self._ids = itertools.count(1)
        self._watch = ResultWatch(ns, getattr(control_msgs(), result_type), self.transport)

    def requirement(self) -> Requirement:
        return Requirement("action", self.ns)

    def _publish(self) -> None:
        msg = self._msg
        now = self.transport.stamp()
        msg.header.stamp = now
        msg.goal_id.stamp = now
        msg.goal_id.id = f"{self._prefix}-{next(self._ids)}-{now.to_sec():.6f}"
        super()._publish()

    def close(self) -> None:
        super().close()
        self._watch.close()


class TrajectoryActionWriter(_ActionGoalWriter):
    """Joint targets as FollowJointTrajectory goals (Fetch: its controllers take only actions)."""

    def __init__(self, ns: str, joint_names: Sequence[str], horizon_s: float, transport: Any = None) -> None:
        cm = control_msgs()
        super().__init__(ns, cm.FollowJointTrajectoryActionGoal, "FollowJointTrajectoryActionResult", transport)
        self.joint_names = list(joint_names)
        self.horizon_s = horizon_s
        self._msg = cm.FollowJointTrajectoryActionGoal()
        self._msg.goal.trajectory = trajectory_msg(joint_names)
        set_point(self._msg.goal.trajectory, np.zeros(len(self.joint_names)), horizon_s)

    def send(self, positions: np.ndarray) -> None:
        set_point(self._msg.goal.trajectory, positions)
        self._publish()


class GripperActionWriter(_ActionGoalWriter):
    """Gripper gaps as control_msgs/GripperCommand action goals (Fetch)."""

    def __init__(self, ns: str, max_effort: float, transport: Any = None) -> None:
        cm = control_msgs()
        super().__init__(ns, cm.GripperCommandActionGoal, "GripperCommandActionResult", transport)
        self._msg = cm.GripperCommandActionGoal()
        self._msg.goal.command.max_effort = float(max_effort)

    def send(self, positions: np.ndarray) -> None:
        self._msg.goal.command.position = float(positions[0])
        self._publish()


class TwistWriter(_TopicWriter):
    """Base twists on a geometry_msgs/Twist topic (or TwistStamped with a frame, for Cartesian twist)."""

    def __init__(self, topic: str, stamped: bool = False, frame_id: str = "", transport: Any = None) -> None:
        from geometry_msgs.msg import Twist, TwistStamped

        super().__init__(topic, TwistStamped if stamped else Twist, transport)
        self.stamped = stamped
        self._msg = TwistStamped() if stamped else Twist()
        raw = getattr(self._pub, "publish_raw", None)
        self._raw = None if stamped else raw  # a plain Twist is 6 float64: packed directly
        if stamped:
            self._msg.header.frame_id = frame_id

    def send(self, v: np.ndarray) -> None:
        if self._raw is not None:
            x, y, w = v.tolist() if isinstance(v, np.ndarray) else (float(a) for a in v)
            self._raw(bytearray(_TWIST.pack(x, y, 0.0, 0.0, 0.0, w)), False)
            self.sent += 1
            return
        if self.stamped:
            self._msg.header.stamp = self.transport.stamp()
            twist_to(self._msg.twist, v)
        else:
            twist_to(self._msg, v)
        self._publish()

    def send6(self, v: np.ndarray, frame_id: Optional[str] = None) -> None:
        """A full (vx, vy, vz, wx, wy, wz) twist (Cartesian arm twist); frame_id for this message."""
        if self.stamped:
            self._msg.header.stamp = self.transport.stamp()
            if frame_id is not None:
                self._msg.header.frame_id = frame_id
            twist6_to(self._msg.twist, v)
        else:
            twist6_to(self._msg, v)
        self._publish()
