"""Robot interfaces against the fake-controller simulator: a real roscore, `telemoma sim` as a
subprocess, the interface + channel + control loop in this test process (its rospy node)."""

import logging
import math
import os
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

from conftest import VENV_BIN, wait_for
from telemoma.channel.consolidate import Channel
from telemoma.channel.loop import ControlLoop
from telemoma.channel.schema import Action, ArmAction, ArmCommand, BaseCommand, GripperCommand, TorsoCommand, now
from telemoma.frames import matrix_from_quat, quat_from_yaw
from telemoma.robots import RobotError, create_robot, load_profile

pytestmark = pytest.mark.ros

# What each interface must publish: topic -> ROS type (the real robots' names, shared/ROBOTS.md).
EXPECTED = {
    "tiago": {
        "/arm_left_controller/safe_command": "trajectory_msgs/JointTrajectory",
        "/arm_right_controller/safe_command": "trajectory_msgs/JointTrajectory",
        "/torso_controller/safe_command": "trajectory_msgs/JointTrajectory",
        "/gripper_left_controller/command": "trajectory_msgs/JointTrajectory",
        "/gripper_right_controller/command": "trajectory_msgs/JointTrajectory",
        "/head_controller/command": "trajectory_msgs/JointTrajectory",
        "/key_vel": "geometry_msgs/Twist",
    },
    "hsr": {
        "/hsrb/arm_trajectory_controller/command": "trajectory_msgs/JointTrajectory",
        "/hsrb/gripper_controller/command": "trajectory_msgs/JointTrajectory",
        "/hsrb/head_trajectory_controller/command": "trajectory_msgs/JointTrajectory",
        "/hsrb/command_velocity": "geometry_msgs/Twist",
    },
    "fetch": {
        "/arm_controller/follow_joint_trajectory/goal": "control_msgs/FollowJointTrajectoryActionGoal",
        "/torso_controller/follow_joint_trajectory/goal": "control_msgs/FollowJointTrajectoryActionGoal",
        "/head_controller/follow_joint_trajectory/goal": "control_msgs/FollowJointTrajectoryActionGoal",
        "/gripper_controller/gripper_action/goal": "control_msgs/GripperCommandActionGoal",
        "/teleop/cmd_vel": "geometry_msgs/Twist",
    },
}
JOINT_STATES = {"tiago": "/joint_states", "hsr": "/hsrb/joint_states", "fetch": "/joint_states"}
ODOM = {"tiago": "/mobile_base_controller/odom", "hsr": "/hsrb/odom", "fetch": "/odom"}


class Sim:
    """`telemoma sim --robot R` as a child process (its own process group, always reaped)."""

    def __init__(self, robot: str) -> None:
        self.robot = robot
        self.proc = subprocess.Popen([os.path.join(VENV_BIN, "telemoma"), "-q", "sim", "--robot", robot],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)

    def stop(self) -> None:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGINT)
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(5)


class State:
    """The simulator's own state topics, read independently of the interface under test."""

    def __init__(self, robot: str) -> None:
        import rospy
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import JointState

        self.joints = {}
        self.odom = None
        self.odom_log = []
        self._subs = [rospy.Subscriber(JOINT_STATES[robot], JointState, self._js, queue_size=5),
                      rospy.Subscriber(ODOM[robot], Odometry, self._od, queue_size=50)]

    def _js(self, m) -> None:
        self.joints = dict(zip(m.name, m.position))

    def _od(self, m) -> None:
        p, q, v = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist
        yaw = 2 * math.atan2(q.z, q.w)
        self.odom = (p.x, p.y, yaw, v.linear.x, v.linear.y, v.angular.z)
        self.odom_log.append((time.monotonic(), self.odom))

    def q(self, names):
        return np.array([self.joints[n] for n in names])

    def close(self) -> None:
        for s in self._subs:
            s.unregister()


class Loop:
    """Channel + control loop driving the interface in a background thread, as teleop does."""

    def __init__(self, robot, profile) -> None:
        self.channel = Channel(profile, None, 100.0)
        self.loop = ControlLoop(self.channel, robot, 100.0)
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self.loop.run, kwargs={"stop": self._stop}, daemon=True)
        self.thread.start()

    def stop(self) -> None:
        self._stop.set()
        self.thread.join(2.0)


@pytest.fixture(scope="module", params=["tiago", "hsr", "fetch"])
def rig(request, ros_node):
    import rospy

    robot_name = request.param
    if rospy.has_param("/robot_description"):
        rospy.delete_param("/robot_description")  # the previous robot's sim set it
    sim = Sim(robot_name)
    state = State(robot_name)
    profile = load_profile(robot_name)
    robot = create_robot(profile, connect_timeout_s=20.0)
    try:
        robot.start()
    except Exception:
        sim.stop()
        raise
    loop = Loop(robot, profile)
    yield robot_name, robot, profile, loop, state
    loop.stop()
    robot.stop()
    state.close()
    sim.stop()


def chain_state(robot, state):
    """Arm-base-frame EE pose of the interface's arm, from the simulator's joint_states + FK."""
    side = robot.profile.arms[0]
    part = robot.arms[side]
    q = state.q(part.state_names)
    if part.virtual:
        q = np.concatenate([np.zeros(3), q])
    pos, quat = part.chain.fk(q)
    return side, np.asarray(pos), np.asarray(quat)


def ee_in_odom(robot, state, robot_name):
    """EE position in the odom frame (the HSR base moves with whole-body IK)."""
    _, pos, _ = chain_state(robot, state)
    x, y, yaw = state.odom[:3]
    return np.array([x, y, 0.0]) + matrix_from_quat(quat_from_yaw(yaw)) @ pos


def submit_for(loop, seconds, make, rate=50.0):
    t_end = time.monotonic() + seconds
    k = 0
    while time.monotonic() < t_end:
        for s in make(k):
            loop.channel.submit(s)
        k += 1
        time.sleep(1.0 / rate)
    return k


def submit_n(loop, n, make, rate=50.0):
    """Exactly `n` samples at about `rate` (a busy machine stretches the time, never drops a sample)."""
    t0 = time.monotonic()
    for k in range(n):
        for s in make(k):
            loop.channel.submit(s)
        time.sleep(max(0.0, t0 + (k + 1) / rate - time.monotonic()))
    return n


def test_commands_appear_on_the_real_topics_with_the_real_types(rig):
    import rosgraph
    import rospy

    robot_name, robot, profile, loop, state = rig
    side = profile.arms[0]
    # Drive every part once so that every writer has published.
    submit_for(loop, 0.6, lambda k: [
        ArmCommand(side=side, source="t", delta=np.zeros(6) if k == 0 else np.array([0.001, 0, 0, 0, 0, 0])),
        GripperCommand(side=side, opening=0.5, source="t"),
        BaseCommand(twist=np.array([0.05, 0.0, 0.0]), source="t"),
        TorsoCommand(source="t", delta=0.0005)])
    robot.apply(Action(stamp=now(), arms={}, grippers={}, base=np.zeros(3), head=(0.05, 0.0, True)))
    master = rosgraph.Master(rospy.get_name())
    types = dict(master.getTopicTypes())
    pubs = {t: nodes for t, nodes in master.getSystemState()[0]}
    me = rospy.get_name()
    for topic, typ in EXPECTED[robot_name].items():
        assert types.get(topic) == typ, f"{topic}: {types.get(topic)}"
        assert me in pubs.get(topic, []), f"{topic} is not published by the interface"
    coupled = robot.torso is not None and robot.torso.coupled is not None  # HSR: torso = arm_lift
    for part in [f"{side}_arm", f"{side}_gripper", "base", "head"] + ([] if coupled else ["torso"]):
        assert robot.sent.get(part, 0) > 0, f"nothing sent for {part}: {robot.sent}"


def test_ee_follows_a_5cm_delta_to_within_5mm(rig):
    robot_name, robot, profile, loop, state = rig
    side = profile.arms[0]
    wait_for(lambda: state.odom is not None and state.joints, 5, what="simulator state")
    time.sleep(0.3)
    start = ee_in_odom(robot, state, robot_name)
    step = np.array([0.006, 0.0, 0.008, 0, 0, 0])  # 1 cm per sample, 5 samples: 3 cm forward, 4 cm up

    def make(k):
        d = np.zeros(6) if k == 0 or k > 5 else step
        return [ArmCommand(side=side, source="t", delta=d, engaged=True)]

    submit_for(loop, 1.5, make)
    target = np.array([0.03, 0.0, 0.04])
    # settled within 5 mm (hold after the stream stops); a busy machine may take longer than the usual 0.8 s
    wait_for(lambda: np.linalg.norm(ee_in_odom(robot, state, robot_name) - start - target) < 0.005, 5,
             what="the end effector to settle within 5 mm of the 5 cm delta")
    time.sleep(0.3)  # and it stays there
    moved = ee_in_odom(robot, state, robot_name) - start
    assert np.linalg.norm(moved - target) < 0.005, moved


def test_odometry_follows_a_commanded_twist_and_a_stopped_stream_stops_the_base(rig):
    robot_name, robot, profile, loop, state = rig
    wait_for(lambda: state.odom is not None, 5, what="odometry")
    x0, y0, yaw0 = state.odom[:3]
    vy = 0.0 if profile.base == "diff" else 0.1
    twist = np.array([0.2, vy, 0.0])
    t_first = time.monotonic()
    submit_for(loop, 1.5, lambda k: [BaseCommand(twist=twist, source="t")])
    t_last = now()
    # the velocity while the stream ran (received after the 0.5 s ramp-up, before the stream ended): read
    # from the log, not after this thread got round to it (by then the base may rightly have stopped)
    v_moving = [o for t, o in state.odom_log if t_first + 0.5 < t <= t_last][-1][3:]
    assert abs(v_moving[0] - 0.2) < 0.03 and abs(v_moving[1] - vy) < 0.03, v_moving
    wait_for(lambda: abs(state.odom[3]) < 1e-3 and abs(state.odom[4]) < 1e-3, 2.0, what="base to stop")
    stopped = next(t for t, o in state.odom_log if t > t_last and abs(o[3]) < 1e-3 and abs(o[4]) < 1e-3)
    assert stopped - t_last < 0.25, f"base stopped {stopped - t_last:.3f} s after the last command"
    x1, y1, _ = state.odom[:3]
    c, s = math.cos(yaw0), math.sin(yaw0)
    fwd = c * (x1 - x0) + s * (y1 - y0)
    lat = -s * (x1 - x0) + c * (y1 - y0)
    assert 0.2 < fwd < 0.35, fwd  # 1.5 s at 0.2 m/s, less the acceleration ramp
    assert abs(lat - vy * fwd / 0.2) < 0.05, lat


def test_gripper_and_torso_move(rig):
    robot_name, robot, profile, loop, state = rig
    side = profile.arms[0]
    g = robot.grippers[side]
    submit_for(loop, 1.5, lambda k: [GripperCommand(side=side, opening=0.0, source="t")])
    wait_for(lambda: g.opening(state.q(g.state_joints)) < 0.1, 3, what="gripper to close")
    submit_for(loop, 1.5, lambda k: [GripperCommand(side=side, opening=1.0, source="t")])
    wait_for(lambda: g.opening(state.q(g.state_joints)) > 0.9, 3, what="gripper to open")
    t0 = state.joints["torso_lift_joint"]
    n = submit_for(loop, 1.0, lambda k: [TorsoCommand(source="t", delta=0.001)])  # ~50 mm/s for 1 s
    time.sleep(0.5)
    rise = state.joints["torso_lift_joint"] - t0
    assert abs(rise - 0.001 * n) < 0.008, (rise, n)


def test_single_arm_robots_ignore_the_absent_arm(rig, caplog):
    robot_name, robot, profile, loop, state = rig
    if len(profile.arms) == 2:
        pytest.skip("Tiago++ has both arms")
    absent = "left" if profile.arms[0] == "right" else "right"
    before = dict(robot.sent)
    # Through the channel: the absent slot is simply not consolidated.
    submit_for(loop, 0.3, lambda k: [ArmCommand(side=absent, source="t", delta=np.array([0.001, 0, 0, 0, 0, 0]))])
    # Directly at the interface: reported once, never an error, nothing sent.
    act = ArmAction(mode="delta", delta=np.array([0.001, 0, 0, 0, 0, 0]), engaged=True, stamp=now())
    with caplog.at_level(logging.WARNING, logger="telemoma.robot"):
        for _ in range(20):
            robot.apply(Action(stamp=now(), arms={absent: act}, grippers={absent: 0.0}, base=np.zeros(3)))
    msgs = [r.getMessage() for r in caplog.records if f"no {absent} arm slot" in r.getMessage()]
    assert len(msgs) <= 1  # once per interface (it may have been reported by an earlier test)
    assert robot.sent.get(f"{absent}_arm", 0) == 0 and robot.sent.get(f"{absent}_gripper", 0) == 0
    assert robot.sent.get(f"{profile.arms[0]}_arm", 0) == before.get(f"{profile.arms[0]}_arm", 0)


def test_start_without_a_robot_names_what_is_missing(ros_node):
    robot = create_robot(load_profile("fetch"), connect_timeout_s=0.5, joint_states="/nothing/joint_states")
    t = time.monotonic()
    with pytest.raises(RobotError) as exc:
        robot.start()
    assert time.monotonic() - t < 5.0
    msg = str(exc.value)
    assert "/nothing/joint_states" in msg and "ROS_MASTER_URI=" in msg and "telemoma sim --robot fetch" in msg


def test_bad_interface_settings_are_rejected_with_the_key():
    with pytest.raises(RobotError, match="arm_command"):
        create_robot(load_profile("tiago"), arm_command="raw")
    with pytest.raises(RobotError, match="unknown option key 'arm_topicz'"):
        create_robot(load_profile("tiago"), arm_topicz="/x")
    with pytest.raises(RobotError, match="horizon_s"):
        create_robot(load_profile("hsr"), horizon_s=-1.0)

