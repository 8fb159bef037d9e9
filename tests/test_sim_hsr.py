"""The HSR-B simulator: everything under /hsrb, torso coupled to arm_lift_joint, gripper on
hand_motor_joint without a state topic, 0.5 s base command timeout."""

import math
import time

import pytest

from conftest import wait_for
from test_sim_support import (
    PREEMPTED,
    REJECTED,
    SUCCEEDED,
    Latest,
    action_client,
    assert_action,
    fjt_goal,
    graph,
    joint_positions,
    publish_for,
    sim_fixture,
    state_fixture,
    trajectory,
    wait_connected,
    wall,
)

pytestmark = pytest.mark.ros
sim = sim_fixture("hsr")
ARM = ["arm_lift_joint", "arm_flex_joint", "arm_roll_joint", "wrist_flex_joint", "wrist_roll_joint"]


ros = state_fixture("/hsrb/joint_states", "/hsrb/odom")


def test_exposes_the_real_interfaces(ros) -> None:
    types, pubs, subs, _ = graph()
    for ns in ("/hsrb/arm_trajectory_controller", "/hsrb/head_trajectory_controller"):
        assert types[f"{ns}/command"] == "trajectory_msgs/JointTrajectory" and f"{ns}/command" in subs
        assert types[f"{ns}/state"] == "control_msgs/JointTrajectoryControllerState" and f"{ns}/state" in pubs
        assert_action(types, f"{ns}/follow_joint_trajectory", "control_msgs/FollowJointTrajectory")
    g = "/hsrb/gripper_controller"
    assert types[f"{g}/command"] == "trajectory_msgs/JointTrajectory"
    assert_action(types, f"{g}/follow_joint_trajectory", "control_msgs/FollowJointTrajectory")
    assert f"{g}/state" not in pubs  # the real gripper controller publishes no state
    assert types["/hsrb/command_velocity"] == "geometry_msgs/Twist" and "/hsrb/command_velocity" in subs
    assert types["/hsrb/odom"] == "nav_msgs/Odometry" and types["/hsrb/joint_states"] == "sensor_msgs/JointState"
    assert "/joint_states" not in pubs  # HSR's joint states live under /hsrb only
    assert "/torso_controller/command" not in subs


def test_head_joint_order_is_tilt_first(ros) -> None:
    from control_msgs.msg import JointTrajectoryControllerState

    st = Latest("/hsrb/head_trajectory_controller/state", JointTrajectoryControllerState)
    assert st.wait().joint_names == ["head_tilt_joint", "head_pan_joint"]
    st.close()


def test_torso_follows_arm_lift(ros) -> None:
    q = joint_positions(ros["js"].fresh())
    assert q["torso_lift_joint"] == pytest.approx(0.5 * q["arm_lift_joint"])
    c = action_client("/hsrb/arm_trajectory_controller/follow_joint_trajectory")
    goal = [q[j] for j in ARM]
    goal[0] = 0.4
    t_send = wall()
    c.send_goal(fjt_goal(ARM, [(goal, 1.2)]))
    # halfway through the 1.2 s goal on the simulator's clock (joint_states stamps): between start and goal
    t_move, _ = ros["js"].first_stamped(
        lambda m: abs(joint_positions(m)["arm_lift_joint"] - q["arm_lift_joint"]) > 1e-6, t_send, 3)
    _, m = ros["js"].first_stamped(lambda m: True, t_move + 0.6, 3)
    mid = joint_positions(m)
    assert q["arm_lift_joint"] < mid["arm_lift_joint"] < 0.4
    assert mid["torso_lift_joint"] == pytest.approx(0.5 * mid["arm_lift_joint"], abs=1e-9)
    assert c.wait_for_result() and c.get_state() == SUCCEEDED
    end = joint_positions(ros["js"].fresh())
    assert end["arm_lift_joint"] == pytest.approx(0.4, abs=0.02)
    assert end["torso_lift_joint"] == pytest.approx(0.2, abs=0.01)
    c.send_goal(fjt_goal(ARM, [([q[j] for j in ARM], 1.5)]))
    assert c.wait_for_result() and c.get_state() == SUCCEEDED


def test_gripper_command_moves_hand_motor_joint(ros) -> None:
    import rospy
    from trajectory_msgs.msg import JointTrajectory

    pub = rospy.Publisher("/hsrb/gripper_controller/command", JointTrajectory, queue_size=1)
    wait_connected(pub)
    pub.publish(trajectory(["hand_motor_joint"], [([-0.3], 0.5)]))
    wait_for(lambda: abs(joint_positions(ros["js"].msg)["hand_motor_joint"] + 0.3) < 1e-3, 4, what="hand closes")
    q = joint_positions(ros["js"].msg)
    assert q["hand_l_proximal_joint"] == pytest.approx(-0.3, abs=1e-3)  # mimic
    pub.publish(trajectory(["hand_motor_joint"], [([math.nan], 0.5)]))  # refused
    time.sleep(0.3)
    assert joint_positions(ros["js"].fresh())["hand_motor_joint"] == pytest.approx(-0.3, abs=1e-3)
    c = action_client("/hsrb/gripper_controller/follow_joint_trajectory")
    c.send_goal(fjt_goal(["hand_motor_joint"], [([1.0], 0.5)]))
    assert c.wait_for_result() and c.get_state() == SUCCEEDED
    pub.unregister()


def test_action_errors_and_preemption(ros) -> None:
    from telemoma.msgs import control_msgs

    Result = control_msgs().FollowJointTrajectoryResult
    c = action_client("/hsrb/head_trajectory_controller/follow_joint_trajectory")
    c.send_goal(fjt_goal(["head_pan_joint"], [([0.5], 0.5)]))  # partial goal
    assert c.wait_for_result() and c.get_state() == REJECTED
    assert c.get_result().error_code == Result.INVALID_JOINTS
    c.send_goal(fjt_goal(["head_tilt_joint", "head_pan_joint"], [([-1.0, 1.0], 3.0)]))
    time.sleep(0.3)
    c2 = action_client("/hsrb/head_trajectory_controller/follow_joint_trajectory")
    c2.send_goal(fjt_goal(["head_tilt_joint", "head_pan_joint"], [([-0.3, 0.0], 0.8)]))
    assert c.wait_for_result() and c.get_state() == PREEMPTED
    assert c2.wait_for_result() and c2.get_state() == SUCCEEDED


def test_base_timeout_is_half_a_second(ros) -> None:
    import rospy
    from geometry_msgs.msg import Twist

    pub = rospy.Publisher("/hsrb/command_velocity", Twist, queue_size=1)
    wait_connected(pub)
    tw = Twist()
    tw.linear.y, tw.angular.z = 0.1, 0.3  # omni base
    t_last = publish_for(pub, tw, 0.5)
    od = ros["odom"].fresh()
    assert od.twist.twist.linear.y == pytest.approx(0.1) and od.twist.twist.angular.z == pytest.approx(0.3)
    # on the simulator's clock (odometry stamps): still moving 0.3 s after the last command, stopped 0.5 s
    # after it arrived (no sooner than it was sent; - one 50 Hz odometry period), + delivery latency
    _, od = ros["odom"].first_stamped(lambda m: True, t_last + 0.3, 3)
    assert od.twist.twist.linear.y == pytest.approx(0.1)
    t_stop, _ = ros["odom"].first_stamped(lambda m: m.twist.twist.linear.y == 0.0, t_last, 3)
    assert 0.5 - 0.02 < t_stop - t_last < 0.75, t_stop - t_last
    pub.unregister()
