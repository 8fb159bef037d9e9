"""The Tiago simulator enforces what PAL's controllers enforce: goals beyond the soft limits are
rejected (INVALID_GOAL), and a trajectory on `safe_command` stops before the first point that would
self-collide while the same points on the raw `command` are not checked (as on the real robot)."""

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


def test_safe_command_stops_before_a_colliding_point(js, sim) -> None:
    import rospy
    from trajectory_msgs.msg import JointTrajectory

    from telemoma import kinematics as kin
    from telemoma.kinematics.collision import collision_for

    q = joint_positions(js.fresh())
    start = np.array([q[j] for j in ARM_L])
    inside = np.array(INSIDE_TORSO)
    chain = kin.chain_for("tiago", "left")
    sc = collision_for("tiago", chain)
    tree_joints = {j.name for j in kin.UrdfTree(kin.bundled_urdf("tiago")).joints}
    sc.set_positions({n: v for n, v in q.items() if n in tree_joints and n not in ARM_L})
    # five points on the line start -> inside; the last clear one is where the arm must stop
    alphas = [0.2, 0.4, 0.6, 0.8, 1.0]
    points = [start + a * (inside - start) for a in alphas]
    clear = [sc.distance(p)[0] >= 0.0 for p in points]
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
    assert sc.distance(now)[0] >= 0.0
    assert "would collide" in open(sim).read()
    # back home on safe_command: a clear trajectory runs to its end
    pub.publish(trajectory(ARM_L, [(start.tolist(), 1.0)]))
    wait_for(lambda: np.allclose([joint_positions(js.msg)[j] for j in ARM_L], start, atol=2e-3), 5,
             what="the arm back home")
    pub.unregister()
