"""The Tiago++ simulator as a client sees it: real topic/action names and types, trajectories over time,
action results, base odometry and timeout, twist_mux priorities, rejected bad commands, tf, camera."""

import math
import time

import pytest

from conftest import wait_for
from test_sim_support import (
    ABORTED,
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
    trajectory,
    wait_connected,
    wall,
)

pytestmark = pytest.mark.ros
sim = sim_fixture("tiago", "--camera")

ARM_L = [f"arm_left_{i}_joint" for i in range(1, 8)]
ARM_R = [f"arm_right_{i}_joint" for i in range(1, 8)]
READY_L = [0.681, -0.064, 1.44, 2.044, 1.725, 1.165, -0.095]


@pytest.fixture(scope="module")
def ros(sim, ros_node):
    """Test-side handles: the joint states, the odometry, the torso state."""
    from control_msgs.msg import JointTrajectoryControllerState
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState

    import telemoma.msgs  # noqa: F401

    h = {
        "js": Latest("/joint_states", JointState),
        "odom": Latest("/mobile_base_controller/odom", Odometry),
        "arm_l": Latest("/arm_left_controller/state", JointTrajectoryControllerState),
    }
    for v in h.values():
        v.wait(10)
    yield h
    for v in h.values():
        v.close()


def test_exposes_the_real_interfaces(ros) -> None:
    types, pubs, subs, srvs = graph()
    for side in ("left", "right"):
        ns = f"/arm_{side}_controller"
        assert types[f"{ns}/command"] == "trajectory_msgs/JointTrajectory" and f"{ns}/command" in subs
        assert types[f"{ns}/safe_command"] == "trajectory_msgs/JointTrajectory"
        assert types[f"{ns}/state"] == "control_msgs/JointTrajectoryControllerState" and f"{ns}/state" in pubs
        assert_action(types, f"{ns}/follow_joint_trajectory", "control_msgs/FollowJointTrajectory")
        assert_action(types, f"/safe_arm_{side}_controller/follow_joint_trajectory",
                      "control_msgs/FollowJointTrajectory")
        g = f"/gripper_{side}_controller"
        assert types[f"{g}/command"] == "trajectory_msgs/JointTrajectory"
        assert types[f"{g}/state"] == "control_msgs/JointTrajectoryControllerState"
        assert_action(types, f"{g}/follow_joint_trajectory", "control_msgs/FollowJointTrajectory")
        assert {f"{g}/grasp", f"{g}/release", f"{ns}/query_state"} <= srvs
    for ns in ("/torso_controller", "/head_controller"):
        assert types[f"{ns}/command"] == "trajectory_msgs/JointTrajectory"
        assert types[f"{ns}/state"] == "control_msgs/JointTrajectoryControllerState"
        assert_action(types, f"{ns}/follow_joint_trajectory", "control_msgs/FollowJointTrajectory")
    assert types["/torso_controller/safe_command"] == "trajectory_msgs/JointTrajectory"
    assert types["/mobile_base_controller/cmd_vel"] == "geometry_msgs/Twist"
    assert "/mobile_base_controller/cmd_vel" in subs and "/mobile_base_controller/cmd_vel" in pubs  # mux output
    for mux_in in ("/key_vel", "/joy_vel", "/nav_vel", "/tab_vel", "/phone_vel"):
        assert types[mux_in] == "geometry_msgs/Twist" and mux_in in subs
    assert types["/mobile_base_controller/odom"] == "nav_msgs/Odometry"
    assert types["/joint_states"] == "sensor_msgs/JointState"
    assert types["/tf"] == "tf2_msgs/TFMessage" and types["/tf_static"] == "tf2_msgs/TFMessage"
    assert types["/xtion/rgb/image_raw"] == "sensor_msgs/Image"
    assert types["/xtion/rgb/camera_info"] == "sensor_msgs/CameraInfo"
    assert types["/xtion/rgb/image_raw/compressed"] == "sensor_msgs/CompressedImage"


def test_initial_pose_and_description(ros) -> None:
    import rospy

    q = joint_positions(ros["js"].msg)
    assert [round(q[j], 3) for j in ARM_L] == READY_L
    assert q["torso_lift_joint"] == pytest.approx(0.15)
    # mimic joints of the grippers are published too
    assert "gripper_left_right_outer_knuckle_joint" in q
    assert "<robot name=\"tiago_dual\"" in rospy.get_param("/robot_description")


def test_state_topic_rate(ros) -> None:
    st = ros["arm_l"]
    t0 = wall()
    rate = len(st.stamped_between(t0, t0 + 1.0))  # one second of the simulator's ticks
    assert 35 <= rate <= 70, rate
    assert st.msg.joint_names == ARM_L and len(st.msg.actual.positions) == 7


def test_command_trajectory_moves_over_its_duration(ros) -> None:
    import rospy
    from trajectory_msgs.msg import JointTrajectory

    pub = rospy.Publisher("/arm_left_controller/command", JointTrajectory, queue_size=1)
    wait_connected(pub)
    start = [ros["arm_l"].fresh().actual.positions[i] for i in range(7)]
    goal = list(start)
    goal[0] += 0.3
    goal[3] -= 0.2
    t_send = wall()
    pub.publish(trajectory(ARM_L, [(goal, 1.0)]))
    # on the simulator's clock (its state stamps): from the first tick that moved the arm, 0.5 s later it is
    # about halfway along (linear interpolation), not jumped; it arrives no sooner than the 1 s duration
    t_move, _ = ros["arm_l"].first_stamped(lambda m: abs(m.actual.positions[0] - start[0]) > 1e-6, t_send, 3)
    _, mid = ros["arm_l"].first_stamped(lambda m: True, t_move + 0.5, 3)
    frac = (mid.actual.positions[0] - start[0]) / 0.3
    assert 0.25 < frac < 0.85, frac
    t_done, done = ros["arm_l"].first_stamped(lambda m: abs(m.actual.positions[0] - goal[0]) < 1e-3, t_send, 4)
    assert t_done - t_move >= 0.95 - 0.02, t_done - t_move  # - one 50 Hz state period
    assert done.actual.positions[3] == pytest.approx(goal[3], abs=1e-3)
    pub.unregister()


def test_velocity_limit_slows_a_too_fast_trajectory(ros) -> None:
    """The torso moves 0.1 m in 0.2 s on paper; its 0.07 m/s limit makes it take ~1.4 s."""
    import rospy
    from trajectory_msgs.msg import JointTrajectory

    pub = rospy.Publisher("/torso_controller/safe_command", JointTrajectory, queue_size=1)
    wait_connected(pub)
    z0 = joint_positions(ros["js"].fresh())["torso_lift_joint"]
    t_send = wall()
    pub.publish(trajectory(["torso_lift_joint"], [([z0 + 0.1], 0.2)]))
    # 0.6 s after it started moving (the simulator's joint_states stamps): limited to 0.07 m/s, not 0.5 m/s
    t_move, _ = ros["js"].first_stamped(lambda m: abs(joint_positions(m)["torso_lift_joint"] - z0) > 1e-6, t_send, 3)
    _, m = ros["js"].first_stamped(lambda m: True, t_move + 0.6, 3)
    z = joint_positions(m)["torso_lift_joint"]
    assert 0.02 < z - z0 < 0.06, z - z0
    wait_for(lambda: abs(joint_positions(ros["js"].msg)["torso_lift_joint"] - (z0 + 0.1)) < 1e-3, 3,
             what="torso to arrive")
    pub.publish(trajectory(["torso_lift_joint"], [([z0], 0.2)]))
    wait_for(lambda: abs(joint_positions(ros["js"].msg)["torso_lift_joint"] - z0) < 1e-3, 4, what="torso back")
    pub.unregister()


def test_action_success_invalid_joints_invalid_goal(ros) -> None:
    from telemoma.msgs import control_msgs

    Result = control_msgs().FollowJointTrajectoryResult
    c = action_client("/head_controller/follow_joint_trajectory")
    c.send_goal(fjt_goal(["head_2_joint", "head_1_joint"], [([-0.2, 0.3], 0.5)]))  # any joint order
    assert c.wait_for_result()
    assert c.get_state() == SUCCEEDED and c.get_result().error_code == Result.SUCCESSFUL
    q = joint_positions(ros["js"].fresh())
    assert q["head_1_joint"] == pytest.approx(0.3, abs=0.02) and q["head_2_joint"] == pytest.approx(-0.2, abs=0.02)

    c.send_goal(fjt_goal(["head_1_joint", "head_9_joint"], [([0.0, 0.0], 0.5)]))
    assert c.wait_for_result()
    assert c.get_state() == REJECTED and c.get_result().error_code == Result.INVALID_JOINTS
    assert "head_9_joint" in c.get_result().error_string

    c.send_goal(fjt_goal(["head_1_joint", "head_2_joint"], [([3.0, 0.0], 0.5)]))  # pan limit is 1.309
    assert c.wait_for_result()
    assert c.get_state() == REJECTED and c.get_result().error_code == Result.INVALID_GOAL

    c.send_goal(fjt_goal(["head_1_joint", "head_2_joint"], [([math.nan, 0.0], 0.5)]))
    assert c.wait_for_result()
    assert c.get_state() == REJECTED and c.get_result().error_code == Result.INVALID_GOAL
    q2 = joint_positions(ros["js"].fresh())
    assert q2["head_1_joint"] == pytest.approx(q["head_1_joint"], abs=1e-6)


def test_goal_preemption_and_cancel(ros) -> None:
    c1 = action_client("/arm_right_controller/follow_joint_trajectory")
    c2 = action_client("/safe_arm_right_controller/follow_joint_trajectory")  # same controller
    q0 = [joint_positions(ros["js"].fresh())[j] for j in ARM_R]
    far = list(q0)
    far[0] -= 0.5
    c1.send_goal(fjt_goal(ARM_R, [(far, 3.0)]))
    time.sleep(0.5)
    c2.send_goal(fjt_goal(ARM_R, [(q0, 1.0)]))
    assert c1.wait_for_result() and c1.get_state() == PREEMPTED
    assert c2.wait_for_result() and c2.get_state() == SUCCEEDED
    assert joint_positions(ros["js"].fresh())[ARM_R[0]] == pytest.approx(q0[0], abs=0.02)

    c1.send_goal(fjt_goal(ARM_R, [(far, 2.0)]))
    time.sleep(0.6)
    c1.cancel_goal()
    assert c1.wait_for_result() and c1.get_state() == PREEMPTED
    a = joint_positions(ros["js"].fresh())[ARM_R[0]]
    time.sleep(0.4)
    b = joint_positions(ros["js"].fresh())[ARM_R[0]]
    assert abs(a - b) < 2e-3, "a cancelled controller holds position"
    assert q0[0] - 0.45 < b < q0[0] - 0.05
    c2.send_goal(fjt_goal(ARM_R, [(q0, 1.0)]))
    assert c2.wait_for_result() and c2.get_state() == SUCCEEDED


def test_goal_tolerance_violated_when_too_fast(ros) -> None:
    """Asking the torso for 0.15 m in 0.1 s with a tight goal time: the velocity limit makes it miss."""
    from telemoma.msgs import control_msgs

    c = action_client("/torso_controller/follow_joint_trajectory")
    z0 = joint_positions(ros["js"].fresh())["torso_lift_joint"]
    g = fjt_goal(["torso_lift_joint"], [([z0 + 0.15], 0.1)])
    import rospy

    g.goal_time_tolerance = rospy.Duration.from_sec(0.2)
    c.send_goal(g)
    assert c.wait_for_result()
    assert c.get_state() == ABORTED
    assert c.get_result().error_code == control_msgs().FollowJointTrajectoryResult.GOAL_TOLERANCE_VIOLATED
    c.send_goal(fjt_goal(["torso_lift_joint"], [([z0], 1.0)]))
    c.wait_for_result()


def test_bad_commands_do_not_move_anything(ros, sim) -> None:
    import rospy
    from geometry_msgs.msg import Twist
    from trajectory_msgs.msg import JointTrajectory

    pub = rospy.Publisher("/arm_left_controller/command", JointTrajectory, queue_size=5)
    base = rospy.Publisher("/mobile_base_controller/cmd_vel", Twist, queue_size=5)
    wait_connected(pub)
    wait_connected(base)
    before = joint_positions(ros["js"].fresh())
    odom0 = ros["odom"].fresh().pose.pose.position
    q = [before[j] for j in ARM_L]
    bad = [
        trajectory(ARM_L, [([math.nan] + q[1:], 0.5)]),  # NaN
        trajectory(ARM_L, [(q[:5], 0.5)]),  # wrong count
        trajectory(ARM_L[:6] + ["arm_left_8_joint"], [(q, 0.5)]),  # unknown joint
        trajectory(ARM_L[:6], [(q[:6], 0.5)]),  # partial
        trajectory(ARM_L, [([q[0] + 0.1] + q[1:], 0.5), ([q[0] + 0.2] + q[1:], 0.4)]),  # time going back
        trajectory(ARM_L, [([q[0] + 5.0] + q[1:], 0.5)]),  # out of limits
    ]
    for m in bad:
        pub.publish(m)
        time.sleep(0.05)
    tw = Twist()
    tw.linear.x = math.inf
    publish_for(base, tw, 0.2)

    def logged() -> bool:
        log = open(sim).read()
        return "rejected trajectory on /arm_left_controller/command" in log \
            and "ignored command on /mobile_base_controller/cmd_vel" in log

    # the simulator is handling them (its rejections are logged at most once a second, so not one by one);
    # then half a second in which a wrongly accepted command would have moved something
    wait_for(logged, 5, what="the simulator to reject the bad commands")
    time.sleep(0.5)
    after = joint_positions(ros["js"].fresh())
    assert all(abs(after[j] - before[j]) < 1e-9 for j in ARM_L)
    odom1 = ros["odom"].fresh().pose.pose.position
    assert (odom1.x, odom1.y) == pytest.approx((odom0.x, odom0.y), abs=1e-9)
    pub.unregister()
    base.unregister()


def test_base_twist_to_odometry_and_timeout(ros) -> None:
    import rospy
    from geometry_msgs.msg import Twist

    pub = rospy.Publisher("/mobile_base_controller/cmd_vel", Twist, queue_size=1)
    wait_connected(pub)
    o0 = ros["odom"].fresh().pose.pose.position
    tw = Twist()
    tw.linear.x, tw.linear.y = 0.2, -0.1  # omni base: lateral motion
    t_last = publish_for(pub, tw, 1.0)
    od = ros["odom"].fresh()
    assert od.twist.twist.linear.x == pytest.approx(0.2) and od.twist.twist.linear.y == pytest.approx(-0.1)
    assert od.header.frame_id == "odom" and od.child_frame_id == "base_footprint"
    # the controller timeout (0.25 s) stops the base: on the simulator's clock (odometry stamps), 0.25 s
    # after the last command arrived (no sooner than it was sent), + a tick, + the delivery latency
    t_stop, _ = ros["odom"].first_stamped(lambda m: m.twist.twist.linear.x == 0.0, t_last, 2)
    assert 0.25 - 0.02 < t_stop - t_last < 0.45, t_stop - t_last
    p = ros["odom"].fresh().pose.pose.position
    assert p.x - o0.x == pytest.approx(0.2 * 1.25, abs=0.04)  # 1 s of commands + the 0.25 s timeout
    assert p.y - o0.y == pytest.approx(-0.1 * 1.25, abs=0.03)
    time.sleep(0.3)
    assert ros["odom"].fresh().pose.pose.position.x == pytest.approx(p.x, abs=1e-9)
    # rotation in place
    tw = Twist()
    tw.angular.z = 0.5
    publish_for(pub, tw, 0.5)
    assert ros["odom"].fresh().twist.twist.angular.z == pytest.approx(0.5)
    pub.unregister()


def test_twist_mux_priority(ros) -> None:
    import rospy
    from geometry_msgs.msg import Twist

    nav = rospy.Publisher("/nav_vel", Twist, queue_size=1)
    joy = rospy.Publisher("/joy_vel", Twist, queue_size=1)
    wait_connected(nav)
    wait_connected(joy)
    slow, fast = Twist(), Twist()
    slow.linear.x, fast.linear.x = 0.1, 0.3
    end = time.monotonic() + 0.6
    while time.monotonic() < end:  # both inputs live: joystick (100) beats navigation (10)
        nav.publish(slow)
        joy.publish(fast)
        t_stop = wall()
        time.sleep(0.02)
    assert ros["odom"].fresh().twist.twist.linear.x == pytest.approx(0.3)
    # joystick silent (since t_stop): after its 0.5 s timeout navigation drives again
    end = time.monotonic() + 1.2
    while time.monotonic() < end:
        nav.publish(slow)
        time.sleep(0.02)
    # on the simulator's clock (odometry stamps): navigation drives again after the joystick's timeout
    t_nav, _ = ros["odom"].first_stamped(lambda m: m.twist.twist.linear.x == pytest.approx(0.1), t_stop, 2)
    assert 0.4 < t_nav - t_stop < 0.8, t_nav - t_stop
    nav.unregister()
    joy.unregister()


def test_gripper_grasp_service_and_trajectory(ros) -> None:
    import rospy
    from std_srvs.srv import Empty

    rospy.wait_for_service("/gripper_left_controller/grasp", 5)
    rospy.ServiceProxy("/gripper_left_controller/grasp", Empty)()
    wait_for(lambda: joint_positions(ros["js"].msg)["gripper_left_finger_joint"] > 0.79, 3, what="gripper close")
    assert joint_positions(ros["js"].msg)["gripper_left_left_inner_knuckle_joint"] > 0.79  # mimic follows
    c = action_client("/gripper_left_controller/follow_joint_trajectory")
    c.send_goal(fjt_goal(["gripper_left_finger_joint"], [([0.0], 0.5)]))
    assert c.wait_for_result() and c.get_state() == SUCCEEDED
    assert joint_positions(ros["js"].fresh())["gripper_left_finger_joint"] < 0.02


def test_tf_tree(ros) -> None:
    import rospy
    from tf2_msgs.msg import TFMessage

    dyn = Latest("/tf", TFMessage)
    static = Latest("/tf_static", TFMessage)
    d, s = dyn.wait(), static.wait()
    pairs = {(t.header.frame_id, t.child_frame_id) for t in d.transforms}
    assert ("odom", "base_footprint") in pairs
    assert ("torso_fixed_link", "torso_lift_link") in pairs
    assert ("arm_left_6_link", "arm_left_7_link") in pairs
    spairs = {(t.header.frame_id, t.child_frame_id) for t in s.transforms}
    assert ("arm_left_7_link", "arm_left_tool_link") in spairs
    torso = next(t for t in d.transforms if t.child_frame_id == "torso_lift_link")
    z = joint_positions(ros["js"].fresh())["torso_lift_joint"]
    from telemoma.sim.urdf_model import UrdfModel

    origin = UrdfModel.from_string(rospy.get_param("/robot_description")).joints["torso_lift_joint"].xyz
    # torso_lift_joint is prismatic along z: origin + joint value
    assert torso.transform.translation.z == pytest.approx(origin[2] + z, abs=1e-6)
    assert torso.transform.translation.x == pytest.approx(origin[0], abs=1e-9)
    dyn.close()
    static.close()


def test_camera_stream(ros) -> None:
    from sensor_msgs.msg import CameraInfo, CompressedImage, Image

    img = Latest("/xtion/rgb/image_raw", Image)
    info = Latest("/xtion/rgb/camera_info", CameraInfo)
    comp = Latest("/xtion/rgb/image_raw/compressed", CompressedImage)
    a = img.wait(5)
    assert (a.width, a.height, a.encoding, len(a.data)) == (320, 240, "rgb8", 320 * 240 * 3)
    assert a.header.frame_id == "xtion_rgb_optical_frame"
    b = img.fresh(3)
    assert bytes(a.data) != bytes(b.data)  # the pattern moves
    assert info.wait(5).K[0] > 0 and comp.wait(5).data[:2] == b"\xff\xd8"  # JPEG magic
    for x in (img, info, comp):
        x.close()
