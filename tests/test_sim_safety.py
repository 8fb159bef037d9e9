"""The Tiago simulator enforces what PAL's controllers enforce: goals beyond the soft limits are
rejected (INVALID_GOAL), and a trajectory on `safe_command` or the `safe_arm_..._controller` action stops
before the first point that would come closer than the IK's collision margin, while the same points on
the raw `command` are not checked (as on the real robot)."""

import time

import numpy as np
import pytest

from conftest import wait_for
from test_sim_support import (
    REJECTED,
    Latest,
    action_client,
    fjt_goal,
    joint_positions,
    sim_fixture,
    trajectory,
    wait_connected,
)

pytestmark = pytest.mark.ros
sim = sim_fixture("tiago")

ARM_L = [f"arm_left_{i}_joint" for i in range(1, 8)]
# the left gripper inside the torso (tests/test_kinematics_collision.py found it by sampling)
INSIDE_TORSO = [1.174, 0.814, 2.402, 1.85, 1.499, -0.753, -1.325]


@pytest.fixture(scope="module")
def js(sim, ros_node):
    from sensor_msgs.msg import JointState

    h = Latest("/joint_states", JointState)
    h.wait(10)
    yield h
    h.close()


def test_goal_beyond_the_soft_limit_is_rejected(js) -> None:
    from telemoma.msgs import control_msgs

    Result = control_msgs().FollowJointTrajectoryResult
    q = joint_positions(js.fresh())
    goal = [q[j] for j in ARM_L]
    goal[3] = 2.32  # arm 4: soft upper limit 2.2862, <limit> 2.3562
    c = action_client("/arm_left_controller/follow_joint_trajectory")
    c.send_goal(fjt_goal(ARM_L, [(goal, 0.5)]))
    assert c.wait_for_result()
    assert c.get_state() == REJECTED and c.get_result().error_code == Result.INVALID_GOAL
    assert "arm_left_4_joint" in c.get_result().error_string and "2.2862" in c.get_result().error_string


def left_arm_towards_the_torso(q, alphas):
    """Points on the line from the left arm's pose in `q` into the torso, and which of them keep the IK's
    margin (the same collision model, with the rest of the robot where `q` has it)."""
    from telemoma import kinematics as kin
    from telemoma.kinematics.collision import collision_for

    start = np.array([q[j] for j in ARM_L])
    inside = np.array(INSIDE_TORSO)
    sc = collision_for("tiago", kin.chain_for("tiago", "left"))
    tree_joints = {j.name for j in kin.UrdfTree(kin.bundled_urdf("tiago")).joints}
    sc.set_positions({n: v for n, v in q.items() if n in tree_joints and n not in ARM_L})
    points = [start + a * (inside - start) for a in alphas]
    clear = [sc.distance(p)[0] >= sc.margin for p in points]  # the IK's margin, not contact
    return start, points, clear, sc


def test_safe_command_stops_before_a_colliding_point(js, sim) -> None:
    import rospy
    from trajectory_msgs.msg import JointTrajectory

    # five points on the line start -> inside; the last clear one is where the arm must stop
    start, points, clear, sc = left_arm_towards_the_torso(joint_positions(js.fresh()), [0.2, 0.4, 0.6, 0.8, 1.0])
    assert clear[0] and not clear[-1]
    last_clear = points[clear.index(False) - 1]
    pub = rospy.Publisher("/arm_left_controller/safe_command", JointTrajectory, queue_size=1)
    wait_connected(pub)
    pub.publish(trajectory(ARM_L, [(p.tolist(), 0.4 * (k + 1)) for k, p in enumerate(points)]))
    deadline = 0.4 * len(points) + 3.0
    wait_for(lambda: np.allclose([joint_positions(js.msg)[j] for j in ARM_L], last_clear, atol=2e-3), deadline,
             what="the arm to stop at the last clear point")
    time.sleep(0.5)  # and stay there
    now = np.array([joint_positions(js.fresh())[j] for j in ARM_L])
    assert np.allclose(now, last_clear, atol=2e-3)
    assert sc.distance(now)[0] >= sc.margin
    assert "would collide" in open(sim).read()
    # back home on safe_command: a clear trajectory runs to its end
    pub.publish(trajectory(ARM_L, [(start.tolist(), 1.0)]))
    wait_for(lambda: np.allclose([joint_positions(js.msg)[j] for j in ARM_L], start, atol=2e-3), 5,
             what="the arm back home")
    pub.unregister()


def test_safe_action_stops_before_a_colliding_point_and_aborts(js, sim) -> None:
    """The safe FollowJointTrajectory action (/safe_arm_left_controller/...) is guarded like safe_command:
    the arm stops at the last point clear of the margin and the goal ends aborted, naming the pair."""
    from telemoma.msgs import control_msgs

    Result = control_msgs().FollowJointTrajectoryResult
    start, points, clear, sc = left_arm_towards_the_torso(joint_positions(js.fresh()), (0.25, 0.5, 0.75, 1.0))
    assert clear[0] and not clear[-1]
    last_clear = points[clear.index(False) - 1]
    c = action_client("/safe_arm_left_controller/follow_joint_trajectory")
    c.send_goal(fjt_goal(ARM_L, [(p.tolist(), 0.4 * (k + 1)) for k, p in enumerate(points)]))
    assert c.wait_for_result()
    res = c.get_result()
    assert res.error_code == Result.PATH_TOLERANCE_VIOLATED and "would collide" in res.error_string
    now = np.array([joint_positions(js.fresh())[j] for j in ARM_L])
    assert np.allclose(now, last_clear, atol=0.02)  # stopped there (within the goal tolerance)
    assert sc.distance(now)[0] >= sc.margin - 1e-3
    # home again on the safe action: clear, so it succeeds
    c.send_goal(fjt_goal(ARM_L, [(start.tolist(), 1.0)]))
    assert c.wait_for_result()
    assert c.get_result().error_code == Result.SUCCESSFUL


def test_check_uses_the_ik_margin_and_lets_an_arm_inside_it_move_out() -> None:
    """No ROS: the check's threshold is the profile's collision.margin (or the one given); a point inside
    the margin is refused only when it gets nearer than the point before it."""
    from telemoma import kinematics as kin
    from telemoma.kinematics.collision import load_collision
    from telemoma.sim.collision_check import SafeCommandCheck, guarded

    urdf = kin.bundled_urdf("tiago")
    check = SafeCommandCheck(urdf, "tiago")
    assert check.threshold == pytest.approx(load_collision("tiago").margin)
    assert SafeCommandCheck(urdf, "tiago", margin=0.05).threshold == pytest.approx(0.05)
    with pytest.raises(ValueError, match="margin"):
        SafeCommandCheck(urdf, "tiago", margin=float("nan"))
    assert guarded("/arm_left_controller/safe_command") and guarded("/safe_arm_left_controller/follow_joint_trajectory")
    assert guarded("/torso_controller/safe_command")
    assert not guarded("/arm_left_controller/command") and not guarded("/arm_left_controller/follow_joint_trajectory")
    import yaml

    from telemoma.paths import project_root

    init = yaml.safe_load(open(f"{project_root()}/python/telemoma/sim/robots/tiago.yaml"))["initial_positions"]
    base = dict(init)
    inside = np.array(INSIDE_TORSO)
    home = np.array([init[j] for j in ARM_L])

    def at(p):
        return dict(base, **{n: float(v) for n, v in zip(ARM_L, p)})

    d_deep = check.distance(at(inside))[0]
    line = np.array([inside + a * (home - inside) for a in (0.02, 0.04, 0.06)])
    d_line = [check.distance(at(p))[0] for p in line]
    assert d_deep < check.threshold and d_line[0] > d_deep and d_line == sorted(d_line)  # inside, moving out
    assert check.first_collision(at(inside), ARM_L, line) is None
    # the way back in is stopped at its first point nearer than the one before it
    hit = check.first_collision(at(line[-1]), ARM_L, np.vstack([line[::-1][1:], inside[None, :]]))
    assert hit is not None and hit[0] == 0 and hit[1] < check.threshold
