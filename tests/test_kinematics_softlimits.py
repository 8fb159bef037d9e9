"""Soft limits (<safety_controller>): what the chains, the URDF tree, the IKs and the simulator's
controllers use. No global or tracking IK answer leaves them (10,000 Tiago queries, fewer elsewhere)."""

import numpy as np
import pytest

from telemoma import kinematics as kin
from telemoma.sim import trajectory as tj
from telemoma.sim.joints import JointStore
from telemoma.sim.urdf_model import UrdfModel

ALL_CHAINS = [(r, n) for r in ("fetch", "tiago", "hsr") for n in kin.CHAINS[r]]


@pytest.mark.parametrize("robot", ["fetch", "tiago", "hsr"])
def test_chains_tree_and_limit_readers_agree_on_soft_limits(robot):
    from telemoma.robots.urdf_limits import joint_limits

    urdf = kin.bundled_urdf(robot)
    tree = kin.UrdfTree(urdf)
    model = UrdfModel.from_string(urdf)
    for name in kin.CHAINS[robot]:
        chain = kin.chain_for(robot, name)
        hard = kin.Chain(urdf, chain.base, chain.tip, soft_limits=False, **kin.CHAINS[robot][name][2])
        for i, jn in enumerate(chain.joint_names):
            if jn.startswith("base_") and chain.virtual_planar_base:
                continue
            j = tree.joint(jn)
            assert (chain.lower[i], chain.upper[i]) == (j.lower, j.upper)
            assert (hard.lower[i], hard.upper[i]) == (j.hard_lower, j.hard_upper) == \
                (chain.hard_lower[i], chain.hard_upper[i])
            if j.has_soft_limits:
                assert j.lower == max(j.hard_lower, j.soft_lower) and j.upper == min(j.hard_upper, j.soft_upper)
            if j.type != "continuous":  # the simulator's controllers and the robot interface read the same
                assert (model.joints[jn].lower, model.joints[jn].upper) == (j.lower, j.upper)
                lim = joint_limits(urdf, [jn])[jn]
                assert (lim.lower, lim.upper) == (j.lower, j.upper)
    soft = [j for j in tree.joints if j.has_soft_limits]
    if robot == "tiago":  # arms, head, torso carry PAL's soft limits; the arms' are narrower than <limit>
        assert {j.name for j in soft} >= {f"arm_{s}_{i}_joint" for s in ("left", "right") for i in range(1, 8)}
        assert all(j.lower > j.hard_lower for j in soft if j.name.startswith("arm_"))
    else:  # Fetch and HSR: the upstream limits are the controllers' limits
        assert not soft


@pytest.mark.parametrize("robot,name", ALL_CHAINS)
def test_no_ik_answer_outside_the_soft_limits(robot, name):
    """Targets from configurations anywhere within the *hard* limits: some are reachable only outside the
    soft limits; the solver must then fail, never answer outside them."""
    chain = kin.chain_for(robot, name)
    hard = kin.Chain(kin.bundled_urdf(robot), chain.base, chain.tip, soft_limits=False,
                     **kin.CHAINS[robot][name][2])
    n = 10000 if robot == "tiago" and name in ("left", "right_torso") else 1500
    lo, hi = np.asarray(chain.lower), np.asarray(chain.upper)
    for q_true in hard.random_configurations(n, 77):
        q, ok = chain.ik(*chain.fk(q_true), timeout_ms=1.0)
        assert np.all(q >= lo) and np.all(q <= hi), (q_true, q, ok)
    # tracking: seeded at the soft limits, pulled past them
    ik = kin.TrackingIK(chain, weights=kin.default_weights(chain))
    res = kin.TrackingResult()
    rng = np.random.default_rng(3)
    finite = np.isfinite(lo) & np.isfinite(hi)
    mid = np.where(finite, (np.where(finite, lo, 0.0) + np.where(finite, hi, 0.0)) / 2, 0.0)
    for q0 in hard.random_configurations(200, 5):
        q = np.where(finite, np.clip(q0, lo, hi), q0)
        target = hard.fk(np.where(finite, q0 + np.sign(q0 - mid) * 0.1, q0))
        for _ in range(20):
            ik.step(q, target[0], target[1], 0.01 + 0.02 * rng.random(), out=res)
            q = np.array(res.q)
            assert np.all(q >= lo - 1e-12) and np.all(q <= hi + 1e-12)


def test_simulator_rejects_a_trajectory_beyond_the_soft_limits():
    """Between the soft and the hard limit: INVALID_GOAL (control_msgs FollowJointTrajectoryResult -1),
    the code the simulated controller gives every goal outside its limits."""
    model = UrdfModel.from_string(kin.bundled_urdf("tiago"))
    store = JointStore(model, {})
    joints = [f"arm_left_{i}_joint" for i in range(1, 8)]
    limits = store.limits(store.indices(joints))
    j4 = model.joints["arm_left_4_joint"]
    assert limits.upper[3] == j4.upper < j4.hard_upper
    q = [0.0] * 7
    q[3] = (j4.upper + j4.hard_upper) / 2  # inside <limit>, beyond the soft limit
    with pytest.raises(tj.TrajectoryRejected, match="arm_left_4_joint") as exc:
        tj.build(joints, limits, joints, [tj.RawPoint(q, [], 0.5)], 0.0, 1.0, None, np.zeros(7))
    assert exc.value.code == tj.INVALID_GOAL == -1
    q[3] = j4.upper - 0.01
    tj.build(joints, limits, joints, [tj.RawPoint(q, [], 0.5)], 0.0, 1.0, None, np.zeros(7))
