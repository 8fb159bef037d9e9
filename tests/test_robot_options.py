"""Robot-interface options and failure modes against the simulator, each test with its own
simulator (the shared per-robot rig of test_robot_ros.py is torn down before these run)."""

import logging
import time

import numpy as np
import pytest

from conftest import wait_for
from telemoma.channel.schema import Action, ArmAction, ArmCommand, TorsoCommand, now
from telemoma.robots import create_robot, load_profile
from test_robot_ros import Loop, Sim, State, chain_state, submit_for, submit_n

pytestmark = pytest.mark.ros


@pytest.mark.parametrize("robot_name,options,goal_topic", [
    ("fetch", {"arm_controller": "arm_with_torso"}, "/arm_with_torso_controller/follow_joint_trajectory/goal"),
    ("tiago", {"whole_body": "right", "arm_command": "command", "torso_command": "command"},
     "/arm_right_controller/command"),
])
def test_whole_body_options_move_torso_and_arm_together(ros_node, robot_name, options, goal_topic):
    import rospy

    if rospy.has_param("/robot_description"):
        rospy.delete_param("/robot_description")
    sim = Sim(robot_name)
    state = State(robot_name)
    profile = load_profile(robot_name)
    robot = create_robot(profile, connect_timeout_s=20.0, **options)
    try:
        robot.start()
        loop = Loop(robot, profile)
        try:
            wait_for(lambda: state.joints, 5, what="joint states")
            torso0 = state.joints["torso_lift_joint"]
            side = "right"
            part = robot.arms[side]
            assert "torso_lift_joint" in part.chain.joint_names
            ee0 = np.asarray(part.chain.fk(state.q(part.state_names))[0])
            # The torso rises 4 cm while the arm holds its pose in the chain's (base) frame...
            n = submit_for(loop, 1.0, lambda k: [TorsoCommand(source="t", delta=0.0008),
                                                 ArmCommand(side=side, source="t", delta=np.zeros(6))])
            time.sleep(0.7)
            rise = state.joints["torso_lift_joint"] - torso0
            ee1 = np.asarray(part.chain.fk(state.q(part.state_names))[0])
            assert rise > 0.015 and abs(rise - 0.0008 * n) < 0.008, (rise, n)
            # ... and the end effector rises with it (the target moved with the torso joint).
            assert abs((ee1 - ee0)[2] - rise) < 0.01 and np.linalg.norm((ee1 - ee0)[:2]) < 0.01, ee1 - ee0
            import rosgraph

            pubs = dict(rosgraph.Master(rospy.get_name()).getSystemState()[0])
            assert rospy.get_name() in pubs.get(goal_topic, [])
        finally:
            loop.stop()
    finally:
        robot.stop()
        state.close()
        sim.stop()


def test_arms_do_not_move_on_a_state_the_robot_stopped_reporting(ros_node, caplog):
    import rospy

    if rospy.has_param("/robot_description"):
        rospy.delete_param("/robot_description")
    sim = Sim("hsr")
    profile = load_profile("hsr")
    robot = create_robot(profile, connect_timeout_s=20.0)
    try:
        robot.start()
        sim.stop()  # the robot goes away mid-session
        time.sleep(0.7)
        before = robot.sent.get("right_arm", 0)
        act = ArmAction(mode="delta", delta=np.array([0.005, 0, 0, 0, 0, 0]), engaged=True, reanchor=True,
                        stamp=now())
        with caplog.at_level(logging.WARNING, logger="telemoma.robot"):
            for _ in range(10):
                robot.apply(Action(stamp=now(), arms={"right": act}, grippers={"right": None}, base=np.zeros(3)))
                act = ArmAction(mode="delta", delta=np.array([0.005, 0, 0, 0, 0, 0]), engaged=True, stamp=now())
        assert robot.sent.get("right_arm", 0) == before
        assert any("no joint state on /hsrb/joint_states" in r.getMessage() for r in caplog.records)
    finally:
        robot.stop()
        sim.stop()


def test_fetch_cartesian_twist_path_moves_the_gripper_and_stops(ros_node):
    import rospy

    if rospy.has_param("/robot_description"):
        rospy.delete_param("/robot_description")
    sim = Sim("fetch")
    state = State("fetch")
    profile = load_profile("fetch")
    robot = create_robot(profile, connect_timeout_s=20.0, arm_controller="cartesian_twist")
    try:
        robot.start()
        loop = Loop(robot, profile)
        try:
            wait_for(lambda: state.joints, 5, what="joint states")
            side, p0, _ = chain_state(robot, state)
            # A velocity path: a smooth stream (5 cm in 1 s), not a burst the joint limits would cut.
            step = np.array([0.0006, 0.0, 0.0008, 0, 0, 0])
            # exactly 50 steps after the anchor, then 0.5 s of zeros, however slow the machine
            submit_n(loop, 76, lambda k: [ArmCommand(side=side, source="t", delta=step if 0 < k <= 50 else
                                                     np.zeros(6))])
            time.sleep(0.5)
            _, p1, _ = chain_state(robot, state)
            q_after = state.q(robot.arms[side].state_names)
            time.sleep(0.5)  # released (stream stopped): the controller was told to stop
            assert np.abs(state.q(robot.arms[side].state_names) - q_after).max() < 1e-3
            assert np.linalg.norm((p1 - p0) - np.array([0.03, 0.0, 0.04])) < 0.01, p1 - p0
        finally:
            loop.stop()
    finally:
        robot.stop()
        state.close()
        sim.stop()


def test_fetch_cartesian_twist_reaches_the_target_when_ticks_jitter(ros_node):
    """A velocity interface integrates each twist over the *next* interval: with ticks alternating
    5 ms / 35 ms, an open-loop delta/dt (the measured past interval) sent about 3.6x the path. The part
    closes the loop on the target pose, so the path comes out as commanded however the ticks fall."""
    import rospy

    if rospy.has_param("/robot_description"):
        rospy.delete_param("/robot_description")
    sim = Sim("fetch")
    state = State("fetch")
    profile = load_profile("fetch")
    robot = create_robot(profile, connect_timeout_s=20.0, arm_controller="cartesian_twist")
    try:
        robot.start()
        wait_for(lambda: state.joints, 5, what="joint states")
        side, p0, _ = chain_state(robot, state)
        step = np.array([0.0004, 0.0, -0.0004, 0, 0, 0])
        for k in range(100):  # 50 moving ticks (2 cm, 2 cm), then 50 holding ticks
            delta = step if 0 < k <= 50 else np.zeros(6)
            act = ArmAction(mode="delta", delta=delta, engaged=True, reanchor=k == 0, stamp=now())
            robot.apply(Action(stamp=now(), arms={side: act}, grippers={side: None}, base=np.zeros(3)))
            time.sleep(0.005 if k % 2 else 0.035)
        # the holding ticks ended with the target reached: the remaining error decays within them
        robot.apply(Action(stamp=now(), arms={}, grippers={side: None}, base=np.zeros(3)))  # released
        names = robot.arms[side].state_names
        seen = [state.q(names)]

        def settled() -> bool:  # two readings a joint-state period or more apart agree: the arm stopped
            time.sleep(0.05)
            seen.append(state.q(names))
            return np.abs(seen[-1] - seen[-2]).max() < 1e-5

        wait_for(settled, 10, what="the arm at rest after the release")
        _, p1, _ = chain_state(robot, state)
        assert np.linalg.norm((p1 - p0) - np.array([0.02, 0.0, -0.02])) < 0.004, p1 - p0
    finally:
        robot.stop()
        state.close()
        sim.stop()
