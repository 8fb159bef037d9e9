"""ROS message conversion, URDF limits and interface settings of the robot interfaces."""

import math

import numpy as np
import pytest

from telemoma.robots import RobotError
from telemoma.robots.options import resolve
from telemoma.robots.ros_io import Throttled, odometry_to_arrays, relative_pose, set_point, trajectory_msg, twist_to
from telemoma.robots.urdf_limits import joint_limits


def test_trajectory_message_carries_names_positions_and_horizon():
    msg = trajectory_msg(["a", "b"])
    set_point(msg, np.array([0.1, -0.2]), 0.05)
    assert msg.joint_names == ["a", "b"] and len(msg.points) == 1
    assert msg.points[0].positions == [0.1, -0.2]
    assert msg.points[0].time_from_start.to_sec() == pytest.approx(0.05)
    assert msg.header.stamp.to_sec() == 0.0  # "start now" for ros_controllers
    set_point(msg, np.array([0.3, 0.4]))
    assert msg.points[0].positions == [0.3, 0.4] and msg.points[0].time_from_start.to_sec() == pytest.approx(0.05)


def test_twist_and_odometry_conversion():
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry

    t = Twist()
    twist_to(t, np.array([0.1, -0.2, 0.3]))
    assert (t.linear.x, t.linear.y, t.linear.z, t.angular.z) == (0.1, -0.2, 0.0, 0.3)
    o = Odometry()
    o.pose.pose.position.x, o.pose.pose.position.y = 1.0, 2.0
    o.pose.pose.orientation.z, o.pose.pose.orientation.w = math.sin(0.25), math.cos(0.25)
    o.twist.twist.linear.x, o.twist.twist.angular.z = 0.5, -0.1
    pose, vel = odometry_to_arrays(o)
    assert np.allclose(pose, [1.0, 2.0, 0.5]) and np.allclose(vel, [0.5, 0.0, -0.1])


def test_relative_pose_is_expressed_in_the_start_frame():
    origin = np.array([1.0, 1.0, math.pi / 2])  # facing +y
    rel = relative_pose(origin, np.array([1.0, 2.0, math.pi / 2 + 0.1]))
    assert np.allclose(rel, [1.0, 0.0, 0.1])  # 1 m straight ahead
    wrapped = relative_pose(np.array([0.0, 0.0, 3.1]), np.array([0.0, 0.0, -3.1]))
    assert wrapped[2] == pytest.approx(2 * math.pi - 6.2)


def test_joint_limits_from_the_bundled_urdf():
    from telemoma.kinematics import bundled_urdf

    lim = joint_limits(bundled_urdf("hsr"), ["head_tilt_joint", "hand_motor_joint"])
    assert (lim["head_tilt_joint"].lower, lim["head_tilt_joint"].upper) == (-1.57, 0.52)
    assert lim["hand_motor_joint"].upper == pytest.approx(1.24)
    with pytest.raises(RobotError, match="no joint 'nope'"):
        joint_limits(bundled_urdf("hsr"), ["nope"])
    with pytest.raises(RobotError, match="not valid XML"):
        joint_limits("<robot", ["x"])


def test_interface_settings_are_validated():
    spec = {"topic": ("/a", None), "mode": ("x", ("x", "y")), "horizon_s": (0.1, None), "lo": (-0.5, None),
            "flag": (True, None)}
    out = resolve(spec, {"topic": "/b", "lo": -1}, {"mode": "y"}, "robot.yaml")
    assert out == {"topic": "/b", "mode": "y", "horizon_s": 0.1, "lo": -1.0, "flag": True}
    for iface, opts, what in (({"nope": 1}, {}, "unknown interface key 'nope'"),
                              ({}, {"mode": "z"}, "must be one of"),
                              ({}, {"horizon_s": 0.0}, "must be > 0"),
                              ({"flag": 1}, {}, "must be a bool"),
                              ({"topic": 3}, {}, "must be a str")):
        with pytest.raises(RobotError, match=what):
            resolve(spec, iface, opts, "robot.yaml")


def test_joint_state_reader_maps_names_in_any_order(ros_node):
    from sensor_msgs.msg import JointState

    from telemoma.robots.ros_io import JointStateReader

    r = JointStateReader("/telemoma_test/joint_states")
    try:
        assert r.positions(("a", "b")) is None  # nothing yet
        r._on_msg(JointState(name=["b", "a", "c"], position=[2.0, 1.0, 3.0]))
        assert np.allclose(r.positions(("a", "b")), [1.0, 2.0])
        r._on_msg(JointState(name=["a", "c"], position=[1.5, 3.0]))
        assert r.positions(("a", "b")) is None  # a joint is missing: no partial state
        r._on_msg(JointState(name=["a", "b"], position=[float("nan"), 1.0]))
        assert r.positions(("a", "b")) is None  # NaN: never used
        r._on_msg(JointState(name=["a", "b"], position=[7.0]))  # malformed: ignored, the previous one kept
        assert np.allclose(r.positions(("b",)), [1.0])
    finally:
        r.close()


class _Sink:
    """A writer that keeps what it was sent."""

    def __init__(self) -> None:
        self.sent: list = []

    def send(self, values: np.ndarray) -> None:
        self.sent.append(float(values[0]))


def _ticks(period_s: float, rate_hz: float, n: int, jitter_s: float):
    """Drive a Throttled at `rate_hz` ticks whose times alternate early/late by jitter_s; flush each tick."""
    clock = [0.0]
    sink = _Sink()
    w = Throttled(sink, period_s, clock=lambda: clock[0])
    for k in range(n):
        clock[0] = k / rate_hz + (jitter_s if k % 2 else -jitter_s)
        w.send(np.array([float(k)]))
        w.flush()
    return w, sink


@pytest.mark.parametrize("goal_hz,expect", [(100.0, 200), (50.0, 100), (25.0, 50)])
def test_throttled_sends_on_the_nearest_tick_despite_jitter(goal_hz, expect):
    # 100 Hz ticks 2 ms early/late: a 100 Hz writer must send every tick (the old 0.9-period rule
    # held every early tick back by a whole tick), 50 Hz every other tick, 25 Hz every fourth.
    _, sink = _ticks(1.0 / goal_hz, 100.0, 200, 0.002)
    assert abs(len(sink.sent) - expect) <= 2, len(sink.sent)


def test_throttled_final_value_goes_out_on_a_later_flush():
    clock = [0.0]
    sink = _Sink()
    w = Throttled(sink, 0.04, clock=lambda: clock[0])
    assert w.send(np.array([1.0])) is True
    clock[0] = 0.01
    assert w.send(np.array([2.0])) is False  # held back, not dropped
    clock[0] = 0.02
    assert w.flush() is False and sink.sent == [1.0]
    clock[0] = 0.045
    assert w.flush() is True and sink.sent == [1.0, 2.0]
    assert w.flush() is False  # nothing pending: no duplicate goal


def test_trajectory_codec_bytes_equal_genpy_serialisation():
    from io import BytesIO

    from telemoma.robots.conversion import TrajectoryCodec

    names = ["arm_left_1_joint", "arm_left_2_joint", "x"]
    codec = TrajectoryCodec(names, 0.05)
    rng = np.random.default_rng(3)
    for seq in (1, 2, 70000):
        q = rng.normal(size=3)
        msg = trajectory_msg(names)
        set_point(msg, q, 0.05)
        msg.header.seq = seq
        buf = BytesIO()
        msg.serialize(buf)
        raw = codec.encode(q)
        raw[0:4] = seq.to_bytes(4, "little")
        assert bytes(raw) == buf.getvalue()
    with pytest.raises(ValueError, match="expected 3 positions"):
        codec.encode(np.zeros(2))


def test_joint_state_reader_index_maps_follow_a_changed_name_order(ros_node):
    """Index maps are reused while each new message has the same name order (a new list object every
    message, as rospy delivers them) and rebuilt when the order changes; `present` follows it too."""
    from sensor_msgs.msg import JointState

    from telemoma.robots.ros_io import JointStateReader

    r = JointStateReader("/telemoma_test/joint_states_order")
    try:
        r._on_msg(JointState(name=["a", "b", "c"], position=[1.0, 2.0, 3.0]))
        assert r.positions(("c", "a")).tolist() == [3.0, 1.0] and r.present(("a", "x", "c")) == ("a", "c")
        r._on_msg(JointState(name=["a", "b", "c"], position=[1.5, 2.5, 3.5]))  # same order, new list
        assert r.positions(("c", "a")).tolist() == [3.5, 1.5]
        r._on_msg(JointState(name=["c", "x", "a"], position=[9.0, 8.0, 7.0]))  # reordered, b gone, x new
        assert r.positions(("c", "a")).tolist() == [9.0, 7.0]
        assert r.positions(("a", "b")) is None and r.present(("a", "x", "b")) == ("a", "x")
        # a NaN on a joint not asked for does not hide the others; one that is asked for does
        r._on_msg(JointState(name=["c", "x", "a"], position=[9.0, float("nan"), 7.0]))
        assert r.positions(("c", "a")).tolist() == [9.0, 7.0] and r.positions(("x",)) is None
        q = r.positions(("c", "a"))
        with pytest.raises(ValueError):
            q[0] = 0.0  # read-only: shared by every caller this tick
    finally:
        r.close()


def test_arm_environment_by_index_sets_what_the_dict_says(tmp_path):
    """ArmEnvironment.apply_to (indices, skips unchanged positions) gives the model the same positions
    as set_positions(environment()), so the IK sees the same obstacles."""
    from telemoma import clock as _clock
    from telemoma.robots import create_robot, load_profile
    from telemoma.robots.offline import OfflineTransport
    from telemoma.sim.config import load as load_sim
    from telemoma.sim.node import urdf_path
    from telemoma.sim.offline_plant import KinematicPlant

    vclock = _clock.VirtualClock(100.0)
    with _clock.use(vclock):
        bus = OfflineTransport(vclock)
        cfg = load_sim("tiago")
        with open(urdf_path(cfg), encoding="utf-8") as f:
            KinematicPlant(cfg, f.read(), bus, vclock).start()
        robot = create_robot(load_profile("tiago"), transport=bus)
        robot.start()
        try:
            sc, env = robot.collisions["left"]
            left, right = robot.arms["left"], robot.arms["right"].tracker
            right.anchor(robot.arm_q(robot.arms["right"]))
            rng = np.random.default_rng(3)
            seen = set()
            for _ in range(300):
                # the other arm commanded somewhere else than it is measured, the left arm anywhere
                right.q_ref = rng.uniform(right.lower, right.upper)
                q = rng.uniform(left.tracker.lower, left.tracker.upper)
                env.apply_to(sc)
                by_index = sc.distance(q)
                env.apply_to(sc)  # unchanged: skipped, same model
                assert sc.distance(q) == by_index
                d = env()
                assert d["arm_right_1_joint"] == float(right.q_ref[0])  # the command, not the state
                sc.set_positions(d)
                assert sc.distance(q) == by_index
                seen.add(by_index[1])
            assert any("right" in a or "right" in b for a, b in filter(None, seen)), seen  # the other arm mattered
        finally:
            robot.stop()
