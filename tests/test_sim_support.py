"""Shared helpers for the simulator tests (no tests here): start one simulator per test module, read the
ROS graph, keep the latest message of a topic, send trajectories."""

import collections
import math
import os
import time
import xmlrpc.client
from typing import Any, Callable, Deque, Dict, Iterator, List, Sequence, Tuple

import pytest

from conftest import Processes, wait_for

ACTIVE, PREEMPTED, SUCCEEDED, ABORTED, REJECTED = 1, 2, 3, 4, 5  # actionlib_msgs/GoalStatus


def start_sim(tmp_dir: str, robot: str, *extra: str) -> Tuple[Processes, str]:
    """A simulator subprocess; returns (processes, log path) once it logged that it is ready."""
    procs = Processes()
    log_path = os.path.join(tmp_dir, f"sim_{robot}.log")
    log = open(log_path, "w")  # noqa: SIM115  (the child writes to it; closed at teardown)
    t0 = time.monotonic()
    p = procs.telemoma("sim", "--robot", robot, *extra, stdout=log, stderr=log)

    def ready() -> bool:
        if p.poll() is not None:
            pytest.fail(f"sim exited with {p.returncode}:\n{open(log_path).read()}")
        return "ready at" in open(log_path).read()

    wait_for(ready, timeout=20, what=f"the {robot} simulator to start")
    print(f"{robot} sim ready after {time.monotonic() - t0:.2f} s")
    return procs, log_path


def sim_fixture(robot: str, *extra: str):
    @pytest.fixture(scope="module")
    def _sim(ros_master: str, tmp_path_factory) -> Iterator[str]:
        procs, log_path = start_sim(str(tmp_path_factory.mktemp(f"sim_{robot}")), robot, *extra)
        yield log_path
        procs.stop_all()

    return _sim


def state_fixture(joint_states: str, odom: str):
    """Module fixture: test-side subscriptions to a robot's joint states ("js") and odometry ("odom"),
    each with a first message received."""

    @pytest.fixture(scope="module")
    def _ros(sim, ros_node):
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import JointState

        h = {"js": Latest(joint_states, JointState), "odom": Latest(odom, Odometry)}
        for v in h.values():
            v.wait(10)
        yield h
        for v in h.values():
            v.close()

    return _ros


def graph() -> Tuple[Dict[str, str], set, set, set]:
    """(topic -> type, published topics, subscribed topics, services) from the master."""
    master = xmlrpc.client.ServerProxy(os.environ["ROS_MASTER_URI"])
    _, _, types = master.getTopicTypes("/telemoma_tests")
    _, _, (pubs, subs, srvs) = master.getSystemState("/telemoma_tests")
    return dict(types), {t for t, _ in pubs}, {t for t, _ in subs}, {s for s, _ in srvs}


def assert_action(types: Dict[str, str], ns: str, action_type: str) -> None:
    """An actionlib server at `ns`: goal/cancel subscribed, status/result/feedback published, real types."""
    assert types.get(f"{ns}/goal") == f"{action_type}ActionGoal", (ns, types.get(f"{ns}/goal"))
    assert types.get(f"{ns}/result") == f"{action_type}ActionResult"
    assert types.get(f"{ns}/feedback") == f"{action_type}ActionFeedback"
    assert types.get(f"{ns}/status") == "actionlib_msgs/GoalStatusArray"
    assert types.get(f"{ns}/cancel") == "actionlib_msgs/GoalID"


class Latest:
    """The newest message on a topic, with its arrival time; for stamped messages also the last few
    seconds of (header stamp, message), so that timing is read on the simulator's own clock (its tick
    times) instead of when this test process, busy or descheduled, got round to a callback."""

    def __init__(self, topic: str, cls: Any, keep: int = 500) -> None:
        import rospy

        self.msg: Any = None
        self.count = 0
        self.stamp = 0.0
        self.log: Deque[Tuple[float, Any]] = collections.deque(maxlen=keep)
        # the simulator's clock is rospy's wall clock (no /use_sim_time in the tests)
        self.sub = rospy.Subscriber(topic, cls, self._cb, queue_size=50)

    def _cb(self, m: Any) -> None:
        self.msg, self.stamp = m, time.monotonic()
        self.count += 1
        header = getattr(m, "header", None)
        if header is not None:
            self.log.append((header.stamp.to_sec(), m))

    def stamped_between(self, t0: float, t1: float, timeout: float = 5.0) -> List[Tuple[float, Any]]:
        """Messages stamped in [t0, t1] (ROS time), once one stamped after t1 has arrived."""
        wait_for(lambda: self.log and self.log[-1][0] > t1, timeout + max(0.0, t1 - wall()),
                 what=f"a message on {self.sub.name} stamped after {t1:.3f}")
        return [(t, m) for t, m in list(self.log) if t0 <= t <= t1]

    def first_stamped(self, pred: Callable[[Any], bool], after: float = 0.0,
                      timeout: float = 5.0) -> Tuple[float, Any]:
        """The first (stamp, message) stamped after `after` that satisfies `pred`."""

        def find():
            return next(((t, m) for t, m in list(self.log) if t > after and pred(m)), None)

        return wait_for(find, timeout, what=f"a matching message on {self.sub.name}")

    def wait(self, timeout: float = 5.0) -> Any:
        wait_for(lambda: self.msg is not None, timeout, what=f"a message on {self.sub.name}")
        return self.msg

    def fresh(self, timeout: float = 5.0) -> Any:
        """A message that arrived after this call."""
        t = time.monotonic()
        wait_for(lambda: self.stamp > t, timeout, what=f"a new message on {self.sub.name}")
        return self.msg

    def close(self) -> None:
        self.sub.unregister()


def wall() -> float:
    """ROS time (wall clock here: the simulator stamps its messages with it)."""
    import rospy

    return rospy.get_time()


def joint_positions(js_msg: Any) -> Dict[str, float]:
    return dict(zip(js_msg.name, js_msg.position))


def trajectory(joints: Sequence[str], points: Sequence[Tuple[Sequence[float], float]]):
    import rospy
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    msg = JointTrajectory(joint_names=list(joints))
    msg.points = [JointTrajectoryPoint(positions=list(p), time_from_start=rospy.Duration.from_sec(t))
                  for p, t in points]
    return msg


def action_client(ns: str, timeout: float = 10.0):
    import actionlib
    import rospy

    from telemoma.msgs import control_msgs

    client = actionlib.SimpleActionClient(ns, control_msgs().FollowJointTrajectoryAction)
    assert client.wait_for_server(rospy.Duration(timeout)), f"no action server at {ns}"
    return client


def fjt_goal(joints: Sequence[str], points: Sequence[Tuple[Sequence[float], float]]):
    from telemoma.msgs import control_msgs

    g = control_msgs().FollowJointTrajectoryGoal()
    g.trajectory = trajectory(joints, points)
    return g


def publish_for(pub: Any, msg: Any, seconds: float, rate_hz: float = 50.0) -> float:
    """Publish `msg` at about `rate_hz` for `seconds`; returns the ROS time of the last publish."""
    end = time.monotonic() + seconds
    last = wall()
    while time.monotonic() < end:
        pub.publish(msg)
        last = wall()
        time.sleep(1.0 / rate_hz)
    return last


def wait_connected(pub: Any, timeout: float = 5.0) -> None:
    wait_for(lambda: pub.get_num_connections() > 0, timeout, what=f"a subscriber on {pub.name}")


def close(a: Sequence[float], b: Sequence[float], tol: float) -> bool:
    return all(abs(x - y) <= tol for x, y in zip(a, b)) and len(a) == len(b)


def finite(values: List[float]) -> bool:
    return all(math.isfinite(v) for v in values)
