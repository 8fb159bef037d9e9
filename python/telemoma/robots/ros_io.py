"""ROS I/O of the robot interfaces: message conversion (numpy <-> ROS), command writers for
topics and actions, state readers, and the bounded start-up check of the ROS graph.

Writers reuse one message object each: rospy serialises inside `publish()`, so mutating the
message afterwards is safe and keeps the 100 Hz hot path free of per-tick message construction.
Action goals are published on `<ns>/goal` directly (what actionlib's client does on the wire):
a new goal every tick replaces the previous one, so no client-side goal bookkeeping is needed.
"""

import itertools
import logging
import math
import os
import threading
import time
from dataclasses import dataclass
from typing import Callable, Dict, Iterable, List, Optional, Sequence, Set, Tuple

import numpy as np

from ..frames import yaw_from_quat
from ..rosnode import init_node
from .base import RobotError

log = logging.getLogger("telemoma.robot.ros")


# ------------------------------------------------------------------------------------ the node
def ensure_node(name: str = "telemoma_teleop", anonymous: bool = False) -> str:
    """Initialise this process's rospy node once (rospy allows one); returns the node name. The name
    is stable unless `anonymous` (or `__name:=` on the command line)."""
    import rospy

    if not rospy.core.is_initialized():
        _check_master()
        # disable_signals: the teleop session owns SIGINT/SIGTERM so it can stop the base first.
        init_node(name, anonymous=anonymous, disable_signals=True)
    return rospy.get_name()


def master_uri() -> str:
    return os.environ.get("ROS_MASTER_URI", "http://localhost:11311")


def _check_master(timeout: float = 3.0) -> None:
    import rosgraph

    deadline = time.monotonic() + timeout
    while not rosgraph.is_master_online():
        if time.monotonic() > deadline:
            raise RobotError(f"no ROS master at ROS_MASTER_URI={master_uri()}: is the simulator or robot "
                             "running (roscore, `telemoma sim --robot R`)?")
        time.sleep(0.1)


# --------------------------------------------------------------------------- graph requirements
@dataclass(frozen=True)
class Requirement:
    """Something on the ROS graph a robot interface needs before it can command the robot.

    kind: "command" (a topic someone subscribes to), "state" (a topic someone publishes),
    "action" (an action server: `<name>/goal` subscribed and `<name>/status` published),
    "service" (a ROS service).
    """

    kind: str
    name: str

    def describe(self) -> str:
        what = {"command": "command topic", "state": "state topic", "action": "action server",
                "service": "service"}[self.kind]
        return f"{what} {self.name}"


def _graph() -> Tuple[Dict[str, Set[str]], Dict[str, Set[str]], Set[str]]:
    import rosgraph

    me = _node_name()
    pubs, subs, srvs = rosgraph.Master(me).getSystemState()
    mine = {me}
    # a controller publishes something of its own (state, odometry, action status); a node that only
    # listens (rostopic echo, rosbag record, a monitor) publishes nothing but /rosout: not a controller
    talkers = {n for t, ns in pubs if t != "/rosout" for n in ns}
    return ({t: set(n) - mine for t, n in pubs}, {t: (set(n) & talkers) - mine for t, n in subs},
            {t for t, _ in srvs})


def _node_name() -> str:
    import rospy

    return rospy.get_name() if rospy.core.is_initialized() else "/telemoma_probe"


def missing(requirements: Iterable[Requirement]) -> List[Requirement]:
    pubs, subs, srvs = _graph()
    out = []
    for r in requirements:
        if r.kind == "command":
            ok = bool(subs.get(r.name))
        elif r.kind == "state":
            ok = bool(pubs.get(r.name))
        elif r.kind == "service":
            ok = r.name in srvs
        else:
            ok = bool(subs.get(r.name + "/goal")) and bool(pubs.get(r.name + "/status"))
        if not ok:
            out.append(r)
    return out


def wait_for_graph(requirements: Sequence[Requirement], timeout: float, robot: str) -> None:
    """Wait until every requirement is on the graph, or raise RobotError naming the missing ones."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            gone = missing(requirements)
        except OSError as exc:
            raise RobotError(f"lost the ROS master at ROS_MASTER_URI={master_uri()}: {exc}") from exc
        if not gone:
            return
        if time.monotonic() > deadline:
            names = "; ".join(r.describe() for r in gone)
            raise RobotError(f"{robot}: after {timeout:.1f} s these did not appear: {names}. Is the simulator "
                             f"(`telemoma sim --robot {robot}`) or the robot running? ROS_MASTER_URI={master_uri()}")
        time.sleep(0.05)


# ------------------------------------------------------------------------------------ publishers
# "sync": publish() writes to the sockets in the control thread (about 20 us per message here).
# "queued": rospy's per-connection writer threads; publish() then yields to them, which costs about
# 0.2 ms per message on the hot path, but a stalled network link can never block the loop.
_PUBLISH_MODE = {"mode": "sync"}


def set_publish_mode(mode: str) -> None:
    if mode not in ("sync", "queued"):
        raise ValueError(f"publish mode must be 'sync' or 'queued', got {mode!r}")
    _PUBLISH_MODE["mode"] = mode


def publisher(topic: str, msg_type: type):
    import warnings

    import rospy

    if _PUBLISH_MODE["mode"] == "queued":
        return rospy.Publisher(topic, msg_type, queue_size=1, tcp_nodelay=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SyntaxWarning)  # rospy's hint to pass a queue_size
        return rospy.Publisher(topic, msg_type, queue_size=None, tcp_nodelay=True)


# ----------------------------------------------------------------------------------- conversion
def trajectory_msg(joint_names: Sequence[str]):
    """A one-point JointTrajectory for `joint_names` (header stamp 0 = "start now" for ros_controllers)."""
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    msg = JointTrajectory()
    msg.joint_names = list(joint_names)
    msg.points = [JointTrajectoryPoint()]
    return msg


def set_point(msg, positions: np.ndarray, horizon_s: Optional[float] = None) -> None:
    """Positions of the one-point trajectory (and its time_from_start, when given)."""
    pt = msg.points[0]
    pt.positions = positions.tolist()
    if horizon_s is not None:
        import rospy

        pt.time_from_start = rospy.Duration.from_sec(horizon_s)


def twist_to(msg, v: np.ndarray) -> None:
    """Write (vx, vy, wz) into a geometry_msgs/Twist."""
    msg.linear.x, msg.linear.y, msg.linear.z = float(v[0]), float(v[1]), 0.0
    msg.angular.x, msg.angular.y, msg.angular.z = 0.0, 0.0, float(v[2])


def odometry_to_arrays(msg) -> Tuple[np.ndarray, np.ndarray]:
    """nav_msgs/Odometry -> (x, y, yaw) in the odom frame, (vx, vy, wz) in the child (base) frame."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    t = msg.twist.twist
    pose = np.array([p.x, p.y, yaw_from_quat((q.x, q.y, q.z, q.w))])
    vel = np.array([t.linear.x, t.linear.y, t.angular.z])
    return pose, vel


# ------------------------------------------------------------------------------------- writers
class _TopicWriter:
    """What every command writer shares: one publisher of a reused message, a send count, and what
    start() waits for (a subscriber on the command topic)."""

    def __init__(self, topic: str, msg_type) -> None:
        self._pub = publisher(topic, msg_type)
        self.topic = self._pub.resolved_name  # after remapping: what the graph check looks for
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

    def __init__(self, topic: str, joint_names: Sequence[str], horizon_s: float) -> None:
        from trajectory_msgs.msg import JointTrajectory

        super().__init__(topic, JointTrajectory)
        self.joint_names = list(joint_names)
        self.horizon_s = horizon_s
        self._msg = trajectory_msg(joint_names)
        set_point(self._msg, np.zeros(len(self.joint_names)), horizon_s)  # the horizon is fixed: set once

    def send(self, positions: np.ndarray) -> None:
        set_point(self._msg, positions)
        self._publish()


def _control_msgs():
    """control_msgs.msg: the installed package, or ours generated at set-up (clear error if not)."""
    from .. import msgs

    try:
        return msgs.control_msgs()
    except ImportError as exc:
        raise RobotError(str(exc)) from exc


class _ResultWatch:
    """Logs failed action results once per (action, error) so a rejected goal is never silent."""

    def __init__(self, ns: str, result_type: str) -> None:
        import rospy

        cm = _control_msgs()
        self.ns = ns
        self._seen: Set[Tuple[int, str]] = set()
        self.failures = 0
        self._sub = rospy.Subscriber(ns + "/result", getattr(cm, result_type), self._on_result, queue_size=10)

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


_goal_ids = itertools.count(1)


def _goal_id(msg, prefix: str) -> None:
    import rospy

    now = rospy.Time.now()
    msg.header.stamp = now
    msg.goal_id.stamp = now
    msg.goal_id.id = f"{prefix}-{next(_goal_ids)}-{now.to_sec():.6f}"


class _ActionGoalWriter(_TopicWriter):
    """Goals published straight on an action's goal topic (no client-side state machine to slow the
    tick), each with a fresh goal id; failed results are logged once."""

    def __init__(self, ns: str, goal_type, result_type: str) -> None:
        import rospy

        ns = rospy.resolve_name(ns)  # like actionlib: remap the action's namespace, then add /goal
        super().__init__(ns + "/goal", goal_type)
        self.ns = ns
        self._prefix = rospy.get_name()
        self._watch = _ResultWatch(ns, result_type)

    def requirement(self) -> Requirement:
        return Requirement("action", self.ns)

    def _publish(self) -> None:
        _goal_id(self._msg, self._prefix)
        super()._publish()

    def close(self) -> None:
        super().close()
        self._watch.close()


class TrajectoryActionWriter(_ActionGoalWriter):
    """Joint targets as FollowJointTrajectory goals (Fetch: its controllers take only actions)."""

    def __init__(self, ns: str, joint_names: Sequence[str], horizon_s: float) -> None:
        cm = _control_msgs()
        super().__init__(ns, cm.FollowJointTrajectoryActionGoal, "FollowJointTrajectoryActionResult")
        self.joint_names = list(joint_names)
        self.horizon_s = horizon_s
        self._msg = cm.FollowJointTrajectoryActionGoal()
        self._msg.goal.trajectory = trajectory_msg(joint_names)
        set_point(self._msg.goal.trajectory, np.zeros(len(self.joint_names)), horizon_s)

    def send(self, positions: np.ndarray) -> None:
        set_point(self._msg.goal.trajectory, positions)
        self._publish()


class Throttled:
    """At most one send per `period_s`, on the call nearest to when the next one is due: a send goes
    out once `period_s` minus half the usual call interval has passed, so tick jitter neither halves
    the rate (a 10 ms goal period at 100 Hz ticks is every tick, not every other one) nor doubles it
    (a 20 ms period at 100 Hz ticks is every other tick). A value held back goes out on a later
    flush(), so the final target of a motion is never lost (action goals: each one makes the server
    preempt)."""

    def __init__(self, writer, period_s: float, clock: Callable[[], float] = time.monotonic) -> None:
        self.writer = writer
        self.period_s = period_s
        self._clock = clock
        self._last = -math.inf
        self._last_call = -math.inf
        self._call_dt = 0.0  # smoothed interval between send() calls (a pause counts as two periods)
        self._pending: Optional[np.ndarray] = None

    def __getattr__(self, name: str):
        return getattr(self.writer, name)  # requirement(), connected(), close(), ns, topic

    def send(self, values: np.ndarray) -> bool:
        t = self._clock()
        self._call_dt = 0.8 * self._call_dt + 0.2 * min(t - self._last_call, 2.0 * self.period_s)
        self._last_call = t
        return self._try(values, t)

    def _try(self, values: np.ndarray, t: float) -> bool:
        if t - self._last >= self.period_s - 0.5 * min(self._call_dt, self.period_s):
            self.writer.send(values)
            self._last, self._pending = t, None
            return True
        self._pending = values.copy()
        return False

    def flush(self) -> bool:
        if self._pending is None:
            return False
        return self._try(self._pending, self._clock())


class GripperActionWriter(_ActionGoalWriter):
    """Gripper gaps as control_msgs/GripperCommand action goals (Fetch)."""

    def __init__(self, ns: str, max_effort: float) -> None:
        cm = _control_msgs()
        super().__init__(ns, cm.GripperCommandActionGoal, "GripperCommandActionResult")
        self._msg = cm.GripperCommandActionGoal()
        self._msg.goal.command.max_effort = float(max_effort)

    def send(self, positions: np.ndarray) -> None:
        self._msg.goal.command.position = float(positions[0])
        self._publish()


class TwistWriter(_TopicWriter):
    """Base twists on a geometry_msgs/Twist topic (or TwistStamped with a frame, for Cartesian twist)."""

    def __init__(self, topic: str, stamped: bool = False, frame_id: str = "") -> None:
        from geometry_msgs.msg import Twist, TwistStamped

        super().__init__(topic, TwistStamped if stamped else Twist)
        self.stamped = stamped
        self._msg = TwistStamped() if stamped else Twist()
        if stamped:
            self._msg.header.frame_id = frame_id

    def send(self, v: np.ndarray) -> None:
        if self.stamped:
            import rospy

            self._msg.header.stamp = rospy.Time.now()
            twist_to(self._msg.twist, v)
        else:
            twist_to(self._msg, v)
        self._publish()

    def send6(self, v: np.ndarray, frame_id: Optional[str] = None) -> None:
        """A full (vx, vy, vz, wx, wy, wz) twist (Cartesian arm twist); frame_id for this message."""
        t = self._msg.twist if self.stamped else self._msg
        if self.stamped:
            import rospy

            self._msg.header.stamp = rospy.Time.now()
            if frame_id is not None:
                self._msg.header.frame_id = frame_id
        t.linear.x, t.linear.y, t.linear.z = (float(x) for x in v[:3])
        t.angular.x, t.angular.y, t.angular.z = (float(x) for x in v[3:])
        self._publish()


# ------------------------------------------------------------------------------------- readers
class JointStateReader:
    """The newest sensor_msgs/JointState, with cached name -> index maps for fast lookups."""

    def __init__(self, topic: str) -> None:
        import rospy
        from sensor_msgs.msg import JointState

        self._msg = None
        self._received = 0.0
        self._maps: Dict[Tuple[str, ...], Tuple[object, Optional[np.ndarray]]] = {}
        self._lock = threading.Lock()
        self._rejected = 0
        self._sub = rospy.Subscriber(topic, JointState, self._on_msg, queue_size=1, tcp_nodelay=True)
        self.topic = self._sub.resolved_name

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
        self._received = time.monotonic()

    @property
    def received(self) -> float:
        """Monotonic time of the newest accepted message (0 = none yet)."""
        return self._received

    def positions(self, names: Tuple[str, ...]) -> Optional[np.ndarray]:
        """Positions of `names` from the newest message; None if any is absent or non-finite."""
        msg = self._msg
        if msg is None:
            return None
        cached = self._maps.get(names)
        if cached is None or cached[0] is not msg.name:
            # Publishers normally reuse the same name order; rebuild the index map only when not.
            index = {n: i for i, n in enumerate(msg.name)}
            idx = np.array([index.get(n, -1) for n in names], dtype=int)
            cached = (msg.name, None if (idx < 0).any() else idx)
            self._maps[names] = cached
        idx = cached[1]
        if idx is None:
            return None
        q = np.asarray(msg.position, dtype=float)[idx]
        return q if np.all(np.isfinite(q)) else None

    def names(self) -> List[str]:
        msg = self._msg
        return [] if msg is None else list(msg.name)

    def close(self) -> None:
        self._sub.unregister()


class OdometryReader:
    """The newest nav_msgs/Odometry as arrays."""

    def __init__(self, topic: str) -> None:
        import rospy
        from nav_msgs.msg import Odometry

        self.pose: Optional[np.ndarray] = None
        self.velocity = np.zeros(3)
        self._received = 0.0
        self._sub = rospy.Subscriber(topic, Odometry, self._on_msg, queue_size=1, tcp_nodelay=True)
        self.topic = self._sub.resolved_name

    def requirement(self) -> Requirement:
        return Requirement("state", self.topic)

    def _on_msg(self, msg) -> None:
        pose, vel = odometry_to_arrays(msg)
        if not (np.all(np.isfinite(pose)) and np.all(np.isfinite(vel))):
            return
        self.pose, self.velocity = pose, vel
        self._received = time.monotonic()

    @property
    def received(self) -> float:
        return self._received

    def close(self) -> None:
        self._sub.unregister()


def relative_pose(origin: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """(x, y, yaw) of `pose` in the frame of `origin` (both (x, y, yaw) in the same odom frame)."""
    c, s = math.cos(origin[2]), math.sin(origin[2])
    dx, dy = pose[0] - origin[0], pose[1] - origin[1]
    dyaw = (pose[2] - origin[2] + math.pi) % (2 * math.pi) - math.pi
    return np.array([c * dx + s * dy, -s * dx + c * dy, dyaw])
