"""The Fetch simulator: action-only arm/torso/head controllers (no command/state topics), conflicting
arm_with_torso_controller, GripperCommand gripper, cmd_vel mux with its select service, diff drive,
Cartesian twist controller."""

import math
import time

import pytest

from conftest import wait_for
from test_sim_support import (
    PREEMPTED,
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
    wait_connected,
    wall,
)

pytestmark = pytest.mark.ros
sim = sim_fixture("fetch")
ARM = ["shoulder_pan_joint", "shoulder_lift_joint", "upperarm_roll_joint", "elbow_flex_joint",
       "forearm_roll_joint", "wrist_flex_joint", "wrist_roll_joint"]


ros = state_fixture("/joint_states", "/odom")


def test_exposes_the_real_interfaces(ros) -> None:
    types, pubs, subs, srvs = graph()
    for ns in ("/arm_controller", "/arm_with_torso_controller", "/torso_controller", "/head_controller"):
        assert_action(types, f"{ns}/follow_joint_trajectory", "control_msgs/FollowJointTrajectory")
        assert f"{ns}/command" not in subs and f"{ns}/state" not in pubs  # robot_controllers: action only
    assert_action(types, "/gripper_controller/gripper_action", "control_msgs/GripperCommand")
    for t in ("/cmd_vel", "/teleop/cmd_vel", "/base_controller/command"):
        assert types[t] == "geometry_msgs/Twist" and t in subs
    assert "/base_controller/command" in pubs  # the mux output
    assert "/cmd_vel_mux/select" in srvs
    assert types["/odom"] == "nav_msgs/Odometry" and types["/joint_states"] == "sensor_msgs/JointState"
    assert types["/arm_controller/cartesian_twist/command"] == "geometry_msgs/TwistStamped"


def test_select_service_type_is_topic_tools(ros) -> None:
    import rosservice

    assert rosservice.get_service_type("/cmd_vel_mux/select") == "topic_tools/MuxSelect"


def test_gripper_action(ros) -> None:
    import actionlib
    import rospy

    from telemoma.msgs import control_msgs

    cm = control_msgs()
    c = actionlib.SimpleActionClient("/gripper_controller/gripper_action", cm.GripperCommandAction)
    assert c.wait_for_server(rospy.Duration(5))
    c.send_goal(cm.GripperCommandGoal(command=cm.GripperCommand(position=0.02, max_effort=10.0)))
    assert c.wait_for_result() and c.get_state() == SUCCEEDED
    r = c.get_result()
    assert r.reached_goal and r.position == pytest.approx(0.02, abs=0.003)
    q = joint_positions(ros["js"].fresh())
    assert q["l_gripper_finger_joint"] == pytest.approx(0.01, abs=0.002)
    assert q["r_gripper_finger_joint"] == pytest.approx(0.01, abs=0.002)
    c.send_goal(cm.GripperCommandGoal(command=cm.GripperCommand(position=0.5, max_effort=0.0)))  # clamped
    assert c.wait_for_result() and c.get_state() == SUCCEEDED
    assert c.get_result().position == pytest.approx(0.1, abs=0.003)
    c.send_goal(cm.GripperCommandGoal(command=cm.GripperCommand(position=math.nan)))
    assert c.wait_for_result() and c.get_state() == 5  # REJECTED
    assert joint_positions(ros["js"].fresh())["l_gripper_finger_joint"] == pytest.approx(0.05, abs=0.002)


def test_arm_with_torso_preempts_arm_controller(ros) -> None:
    arm = action_client("/arm_controller/follow_joint_trajectory")
    awt = action_client("/arm_with_torso_controller/follow_joint_trajectory")
    q0 = joint_positions(ros["js"].fresh())
    far = [q0[j] for j in ARM]
    far[0] -= 0.8
    arm.send_goal(fjt_goal(ARM, [(far, 3.0)]))
    time.sleep(0.5)
    target = [0.3] + [q0[j] for j in ARM]
    awt.send_goal(fjt_goal(["torso_lift_joint"] + ARM, [(target, 1.5)]))
    assert arm.wait_for_result() and arm.get_state() == PREEMPTED
    assert awt.wait_for_result() and awt.get_state() == SUCCEEDED
    q = joint_positions(ros["js"].fresh())
    assert q["torso_lift_joint"] == pytest.approx(0.3, abs=0.02)
    assert q["bellows_joint"] == pytest.approx(0.15, abs=0.01)  # mimic x0.5
    assert q["shoulder_pan_joint"] == pytest.approx(q0["shoulder_pan_joint"], abs=0.02)


def test_cmd_vel_mux_select_and_diff_drive(ros) -> None:
    import rospy
    from geometry_msgs.msg import Twist
    from std_msgs.msg import String

    from telemoma.msgs import mux_select_srv

    user = rospy.Publisher("/cmd_vel", Twist, queue_size=1)
    teleop = rospy.Publisher("/teleop/cmd_vel", Twist, queue_size=1)
    wait_connected(user)
    wait_connected(teleop)
    a, b = Twist(), Twist()
    a.linear.x, a.linear.y = 0.2, 0.3  # diff drive: linear.y ignored
    b.angular.z = 0.4
    t0 = wall()
    publish_for(user, a, 0.4)
    # read on the simulator's clock (odometry stamps), not after this test thread got round to it
    _, od = ros["odom"].first_stamped(lambda m: m.twist.twist.linear.x == pytest.approx(0.2), t0, 3)
    assert od.twist.twist.linear.y == 0.0
    assert od.child_frame_id == "base_link"
    t1 = wall()
    t_last = publish_for(teleop, b, 0.3)  # not selected: ignored
    assert all(m.twist.twist.angular.z == 0.0 for _, m in ros["odom"].stamped_between(t1, t_last + 0.05))
    select = rospy.ServiceProxy("/cmd_vel_mux/select", mux_select_srv())
    assert select("/teleop/cmd_vel").prev_topic == "/cmd_vel"
    sel = Latest("/cmd_vel_mux/selected", String)
    assert sel.wait().data == "/teleop/cmd_vel"
    sel.close()
    t2 = wall()
    publish_for(teleop, b, 0.3)
    ros["odom"].first_stamped(lambda m: m.twist.twist.angular.z == pytest.approx(0.4), t2, 3)
    with pytest.raises(rospy.ServiceException):
        select("/not_an_input")
    assert select("/cmd_vel").prev_topic == "/teleop/cmd_vel"
    wait_for(lambda: ros["odom"].msg.twist.twist.angular.z == 0.0, 1.0, what="base to stop (0.25 s timeout)")
    user.unregister()
    teleop.unregister()


def test_cartesian_twist_moves_the_wrist_and_stops(ros) -> None:
    import rospy
    from geometry_msgs.msg import TwistStamped

    from telemoma.kinematics import Chain

    chain = Chain(rospy.get_param("/robot_description"), "torso_lift_link", "wrist_roll_link")
    pub = rospy.Publisher("/arm_controller/cartesian_twist/command", TwistStamped, queue_size=1)
    wait_connected(pub)
    q0 = joint_positions(ros["js"].fresh())
    p0, _ = chain.fk([q0[j] for j in chain.joint_names])
    cmd = TwistStamped()
    cmd.header.frame_id = "torso_lift_link"
    cmd.twist.linear.z = 0.05
    t_last = publish_for(pub, cmd, 1.0)
    # on the simulator's clock (joint_states stamps): about 1 s of 5 cm/s when the last command was sent
    _, m1 = ros["js"].first_stamped(lambda m: True, t_last, 3)
    q1 = joint_positions(m1)
    p1, _ = chain.fk([q1[j] for j in chain.joint_names])
    assert p1[2] - p0[2] == pytest.approx(0.05, abs=0.015)
    assert abs(p1[0] - p0[0]) < 0.01 and abs(p1[1] - p0[1]) < 0.01
    # 0.5 s (its command timeout) + 0.3 s for the last command to arrive: stopped, and stays so
    _, ma = ros["js"].first_stamped(lambda m: True, t_last + 0.8, 3)
    _, mb = ros["js"].first_stamped(lambda m: True, t_last + 1.0, 3)
    a, b = joint_positions(ma), joint_positions(mb)
    assert all(abs(a[j] - b[j]) < 1e-9 for j in ARM)
    cmd.header.frame_id = ""  # an empty frame stops at once
    pub.publish(cmd)
    pub.unregister()


def test_arm_goals_every_tick_keep_the_simulator_live(ros) -> None:
    """100 goals/s, each preempting the previous (what the Fetch interface sends): joint_states keep their
    50 Hz, every goal gets its result, the status array reports the last goal, and the arm follows."""
    import numpy as np
    import rospy
    from actionlib_msgs.msg import GoalStatusArray
    from sensor_msgs.msg import JointState

    from telemoma.msgs import control_msgs
    from telemoma.robots.ros_io import TrajectoryActionWriter

    ns = "/arm_controller/follow_joint_trajectory"
    results: list = []
    js_times: list = []
    rsub = rospy.Subscriber(ns + "/result", control_msgs().FollowJointTrajectoryActionResult,
                            lambda m: results.append((m.status.goal_id.id, m.status.status)), queue_size=1000)
    # the simulator's own tick times (header stamps): what its tick thread did, not when this busy test
    # process (sending 100 goals/s, taking 100 results/s) got round to its callbacks
    jsub = rospy.Subscriber("/joint_states", JointState, lambda m: js_times.append(m.header.stamp.to_sec()),
                            queue_size=100)
    status = Latest(ns + "/status", GoalStatusArray)
    writer = TrajectoryActionWriter(ns, ARM, 0.05)
    try:
        wait_for(lambda: writer.connected() and rsub.get_num_connections() > 0, 5, what="the arm action server")
        q0 = joint_positions(ros["js"].fresh())
        target = np.array([q0[j] for j in ARM])
        start_pan, n = target[0], 300
        # the same stream for 1 s without goals: the reference for "kept its rate" on this machine, now
        t_idle = rospy.get_time()
        wait_for(lambda: js_times and js_times[-1] >= t_idle + 1.0, 5, what="1 s of idle joint_states")
        idle = np.array([t for t in js_times if t >= t_idle])
        del js_times[:]
        t0 = time.monotonic()
        r0 = rospy.get_time()
        sent = []
        for k in range(n):
            target[0] = start_pan + 0.3 * math.sin(math.pi * k / n)  # out and back over 3 s, 0.3 rad/s peak
            writer.send(target)
            sent.append(time.monotonic())
            time.sleep(max(0.0, t0 + (k + 1) * 0.01 - time.monotonic()))
        r_end = rospy.get_time()
        wait_for(lambda: len(results) >= n, 10, what=f"{n} results (got {len(results)})")
        # joint_states while goals arrived every 10 ms: no stall and the rate kept (50 Hz configured), both
        # against the idle second above (a regression here fell to 12 Hz and stalled for 100s of ms)
        during = np.array([t for t in js_times if r0 <= t <= r_end])
        idle_rate = (len(idle) - 1) / (idle[-1] - idle[0])
        rate = (len(during) - 1) / (during[-1] - during[0])
        gaps, idle_gap = np.diff(during).max(), np.diff(idle).max()
        assert rate >= 0.85 * min(idle_rate, 50.0), f"joint_states at {rate:.1f} Hz under goals, {idle_rate:.1f} idle"
        assert gaps <= max(0.1, 2 * idle_gap), f"joint_states stalled for {gaps:.3f} s ({idle_gap:.3f} s idle)"
        # every goal but the last was preempted by the next, unless the next one was sent late enough for
        # this one to reach its 50 ms-horizon point first (SUCCEEDED: the sender's 10 ms sleep ran late);
        # none was rejected or aborted, and the last one succeeded
        states = [s for _, s in results[-n:]]
        assert set(states) <= {PREEMPTED, SUCCEEDED} and states[-1] == SUCCEEDED, set(states)
        late = int(np.sum(np.diff(np.array(sent)) > 0.025))  # next goal > 2.5 periods later: may succeed
        assert states.count(PREEMPTED) >= 0.9 * (n - 1) - late, (states.count(PREEMPTED), late)
        last_id = results[-1][0]
        wait_for(lambda: any(s.goal_id.id == last_id and s.status == SUCCEEDED for s in status.msg.status_list),
                 1.0, what="the status array to report the last goal succeeded")
        q = joint_positions(ros["js"].fresh())
        assert q["shoulder_pan_joint"] == pytest.approx(start_pan, abs=0.01)
    finally:
        writer.close()
        rsub.unregister()
        jsub.unregister()
        status.close()
