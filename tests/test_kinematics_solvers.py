"""Global IK, tracking IK (incl. whole-body), base/torso mapping and error handling of telemoma.kinematics."""

import math
import os
import shutil
import socket
import subprocess
import time

import numpy as np
import pytest

from telemoma import kinematics as kin

ALL_CHAINS = [(r, n) for r in ("fetch", "tiago", "hsr") for n in kin.CHAINS[r]]
ISSUE_CHAINS = [c for c in ALL_CHAINS if c != ("hsr", "arm")]  # the 5-DoF HSR arm cannot reach arbitrary poses


def pose_error(chain, q, pos, quat):
    """(max |position component| m, rotation angle rad) between FK(q) and (pos, quat)."""
    p, qq = chain.fk(q)
    dot = abs(float(np.dot(qq, quat)))
    return float(np.max(np.abs(p - pos))), 2 * math.acos(min(1.0, dot))


def within_limits(chain, q, eps=1e-9):
    return bool(np.all(q >= chain.lower - eps) and np.all(q <= chain.upper + eps))


# The solver's budget is wall-clock time: on a busy machine a descheduled test thread loses part of the
# default 5 ms and with it the restarts that solve the hard targets. These tests check what it solves, so
# they give it a budget no scheduler eats; how fast it solves is measured by bench/ (numbers, not asserts).
BUDGET_MS = 250.0


# ----------------------------------------------------------------------------------------------- global IK
@pytest.mark.parametrize("robot,name", ALL_CHAINS)
def test_global_ik_solves_random_reachable_targets(robot, name):
    chain = kin.chain_for(robot, name)
    configs = chain.random_configurations(400, 2024)
    solved = 0
    for q_true in configs:
        pos, quat = chain.fk(q_true)
        q, ok = chain.ik(pos, quat, timeout_ms=BUDGET_MS)
        assert q.shape == (chain.dof,) and np.all(np.isfinite(q))
        assert within_limits(chain, q)
        if ok:
            solved += 1
            perr, rerr = pose_error(chain, q, pos, quat)
            assert perr <= 1e-5 and rerr <= 2e-5, (perr, rerr)
    assert solved >= 399, f"{solved}/400 solved"


def test_global_ik_seed_tol_and_stats():
    chain = kin.chain_for("tiago", "left")
    q_true = chain.random_configurations(1, 5)[0]
    pos, quat = chain.fk(q_true)
    q, ok = chain.ik(pos, quat, seed=q_true, tol=1e-9)
    assert ok and np.allclose(q, q_true, atol=1e-6)
    stats = chain.last_ik_stats()
    assert stats["restarts"] == 0 and stats["max_error"] <= 1e-9
    assert chain.ik_max_iterations == 20
    chain.ik_max_iterations = 5
    assert chain.ik(pos, quat, timeout_ms=BUDGET_MS)[1]
    with pytest.raises(ValueError, match="ik_max_iterations must be >= 1"):
        chain.ik_max_iterations = 0
    q2, ok2 = chain.ik(list(pos), list(quat), seed=chain.nominal, tol=1e-3, timeout_ms=20.0)
    assert ok2 and pose_error(chain, q2, pos, quat)[0] <= 1e-3


def test_global_ik_unreachable_target_fails_within_timeout():
    chain = kin.chain_for("fetch", "arm")
    t0 = time.thread_time()  # CPU time of this thread: what the solver spent, however it was scheduled
    q, ok = chain.ik([3.0, 0.0, 0.5], [0, 0, 0, 1], timeout_ms=5.0)
    elapsed = time.thread_time() - t0
    assert not ok
    assert elapsed < 0.05  # 5 ms budget (+ the 8-iteration chunk between deadline checks), 10x margin
    assert np.all(np.isfinite(q)) and within_limits(chain, q)
    # the best configuration points the arm toward the target
    p, _ = chain.fk(q)
    assert p[0] > 0.9


def test_global_ik_wraps_continuous_joints():
    chain = kin.chain_for("fetch", "arm")
    cont = np.array(chain.continuous)
    for q_true in chain.random_configurations(50, 8):
        q, ok = chain.ik(*chain.fk(q_true), timeout_ms=BUDGET_MS)
        assert ok and np.all(np.abs(q[cont]) <= math.pi)


# --------------------------------------------------------------------------------------------- tracking IK
def run_tracking(tracker, chain, q, pos, quat, ticks, dt=0.01):
    results = []
    for _ in range(ticks):
        r = tracker.step(q, pos, quat, dt)
        assert np.all(np.isfinite(r.q))
        assert within_limits(chain, r.q, 1e-12)
        vmax = chain.velocity_limits * dt
        assert np.all(np.abs(r.q - q) <= vmax + 1e-12)
        results.append(r)
        q = r.q
    return q, results


@pytest.mark.parametrize("robot,name", ISSUE_CHAINS)
def test_tracking_converges_on_reachable_targets(robot, name):
    chain = kin.chain_for(robot, name)
    tracker = kin.TrackingIK(chain, weights=kin.default_weights(chain))
    rng = np.random.default_rng(3)
    starts = chain.random_configurations(30, 77)
    for q0 in starts:
        goal = np.clip(q0 + rng.uniform(-0.2, 0.2, chain.dof), chain.lower, chain.upper)
        pos, quat = chain.fk(goal)
        q, res = run_tracking(tracker, chain, q0, pos, quat, 300)
        assert res[-1].pos_error <= 1e-4, res[-1]
        assert res[-1].rot_error <= 1e-3, res[-1]
        assert not res[-1].clamped
        perr, _ = pose_error(chain, q, pos, quat)
        assert perr <= 1e-4


def test_tracking_result_fields_and_step_delta():
    chain = kin.chain_for("tiago", "right")
    tracker = kin.TrackingIK(chain)
    q0 = chain.nominal
    pos, quat = chain.fk(q0)
    r = tracker.step(q0, pos + [0.01, 0, 0], quat, 0.01)
    assert isinstance(r, kin.TrackingResult)
    assert r.q.shape == (7,) and r.dq.shape == (7,) and np.allclose(r.q - q0, r.dq)
    assert isinstance(r.clamped, bool) and r.pos_error >= 0 and r.rot_error >= 0
    assert np.all(r.base_twist == 0)
    r2 = tracker.step_delta(q0, [0.01, 0, 0], [0, 0, 0], 0.01)
    assert np.allclose(r2.q, r.q, atol=1e-12)
    assert tracker.weights.shape == (7,) and np.allclose(tracker.posture, chain.nominal)


def test_tracking_respects_cartesian_and_velocity_limits_and_flags_clamped():
    chain = kin.chain_for("fetch", "arm")
    tracker = kin.TrackingIK(chain, max_linear_speed=0.5)
    q0 = np.array([0.3, 0.2, 0.0, 1.2, 0.0, 0.8, 0.0])
    pos, quat = chain.fk(q0)
    r = tracker.step(q0, pos + [0.0, 0.0, 0.2], quat, 0.01)  # 20 cm in one tick: limited to 5 mm
    assert r.clamped
    moved = np.linalg.norm(chain.fk(r.q)[0] - pos)
    assert 0.003 < moved <= 0.0051
    q, res = run_tracking(tracker, chain, q0, pos + [0.0, 0.0, 0.2], quat, 200)
    assert res[-1].pos_error <= 1e-4 and not res[-1].clamped


def test_tracking_unreachable_target_is_clamped_never_nan():
    chain = kin.chain_for("fetch", "arm")
    tracker = kin.TrackingIK(chain)
    q = chain.nominal
    far = np.array([2.5, 0.0, 0.3])
    q, res = run_tracking(tracker, chain, q, far, [0, 0, 0, 1], 600)
    assert all(r.clamped for r in res[-100:])
    # it still gets as close as the arm allows: stretched toward the target
    assert res[-1].pos_error < np.linalg.norm(far - chain.fk(chain.nominal)[0])
    assert res[-1].pos_error > 1.0


@pytest.mark.parametrize("q_singular", [np.zeros(7), np.array([0, 0, 0, 0, 0, 0, 0.5])])
def test_tracking_at_singular_configuration_stays_finite(q_singular):
    # Fetch arm straight out (elbow and wrist at 0): shoulder/elbow/wrist singular
    chain = kin.chain_for("fetch", "arm")
    tracker = kin.TrackingIK(chain)
    pos, quat = chain.fk(q_singular)
    r = tracker.step(q_singular, pos, quat, 0.01)
    assert np.all(np.isfinite(r.q)) and not r.clamped and r.pos_error < 1e-6  # posture motion: 2nd order
    # pushing further out along the stretched direction is unreachable
    q, res = run_tracking(tracker, chain, q_singular, pos + [0.3, 0, 0], quat, 100)
    assert res[-1].clamped and np.all(np.isfinite(q))
    # a lateral target from the singular pose is reachable and converges
    q, res = run_tracking(tracker, chain, q_singular, pos + [-0.05, 0.05, 0.05], quat, 300)
    assert res[-1].pos_error <= 1e-4


def test_tracking_posture_pulls_in_null_space_without_moving_ee():
    chain = kin.chain_for("tiago", "left")
    posture = chain.nominal
    tracker = kin.TrackingIK(chain, posture=posture, posture_gain=2.0)
    q0 = np.clip(posture + 0.5, chain.lower, chain.upper)
    pos, quat = chain.fk(q0)
    q, res = run_tracking(tracker, chain, q0, pos, quat, 300)
    assert res[-1].pos_error <= 1e-5
    assert np.linalg.norm(q - posture) < np.linalg.norm(q0 - posture) - 0.05


def test_tracking_input_outside_limits_moves_back():
    chain = kin.chain_for("tiago", "left")
    tracker = kin.TrackingIK(chain)
    q0 = chain.nominal.copy()
    q0[3] = chain.upper[3] + 0.05
    pos, quat = chain.fk(chain.nominal)
    r = tracker.step(q0, pos, quat, 0.01)
    assert np.all(np.isfinite(r.q))
    assert r.q[3] < q0[3] and r.q[3] >= q0[3] - chain.velocity_limits[3] * 0.01 - 1e-12


# --------------------------------------------------------------------------------------------- whole body
def test_hsr_whole_body_moves_base_for_far_targets_and_reports_twist():
    chain = kin.chain_for("hsr", "whole_body")
    weights = kin.default_weights(chain)
    tracker = kin.TrackingIK(chain, weights=weights)
    q0 = np.zeros(8)
    q0[3:] = [0.2, -0.5, 0.0, -1.0, 0.0]
    pos, quat = chain.fk(q0)
    target = pos + [1.0, 0.5, 0.0]  # far beyond what the arm alone can do
    q, res = run_tracking(tracker, chain, q0, target, quat, 800)
    assert res[-1].pos_error <= 1e-4 and res[-1].rot_error <= 1e-3
    assert q[0] > 0.6 and q[1] > 0.3
    twists = np.array([r.base_twist for r in res])
    assert np.max(twists[:, 0]) > 0.1
    # limits hold per axis in the chain frame; the twist is that motion seen from the (turning) base
    assert np.all(np.abs(np.array([r.dq for r in res])[:, :3]) <= chain.velocity_limits[:3] * 0.01 + 1e-12)
    assert np.all(np.linalg.norm(twists[:, :2], axis=1) <= math.hypot(0.3, 0.3) + 1e-9)


def test_hsr_whole_body_base_twist_is_in_base_frame():
    chain = kin.chain_for("hsr", "whole_body")
    tracker = kin.TrackingIK(chain, weights=kin.default_weights(chain))
    q0 = np.zeros(8)
    q0[2] = math.pi / 2  # base turned left: world +x is the base's -y
    q0[3:] = [0.2, -0.5, 0.0, -1.0, 0.0]
    pos, quat = chain.fk(q0)
    r = tracker.step(q0, pos + [0.5, 0, 0], quat, 0.01)
    dq = r.dq
    assert r.base_twist[1] == pytest.approx(-dq[0] / 0.01, abs=1e-9)
    assert r.base_twist[0] == pytest.approx(dq[1] / 0.01, abs=1e-9)
    assert r.base_twist[2] == pytest.approx(dq[2] / 0.01, abs=1e-9)


def test_whole_body_weights_keep_base_and_torso_still_for_small_moves():
    chain = kin.chain_for("hsr", "whole_body")
    tracker = kin.TrackingIK(chain, weights=kin.default_weights(chain))
    q0 = np.zeros(8)
    q0[3:] = [0.2, -0.5, 0.0, -1.0, 0.0]
    pos, quat = chain.fk(q0)
    # 1 cm up: the lift/flex can do it, the base should barely move
    q, res = run_tracking(tracker, chain, q0, pos + [0, 0, 0.01], quat, 100)
    assert res[-1].pos_error <= 1e-4
    assert np.linalg.norm(q[:2] - q0[:2]) < 0.1 * np.linalg.norm(q[3:] - q0[3:]) + 1e-4
    # Tiago torso+arm: the torso stays (almost) put for a small reachable hand move
    tchain = kin.chain_for("tiago", "left_torso")
    tt = kin.TrackingIK(tchain, weights=kin.default_weights(tchain))
    q0 = tchain.nominal.copy()
    q0[4], q0[6] = 1.2, 0.8  # mid-limits is a wrist singularity of Tiago's arm (joints 5 and 7 aligned)
    pos, quat = tchain.fk(q0)
    q, res = run_tracking(tt, tchain, q0, pos + [0.03, 0.0, 0.0], quat, 200)
    assert res[-1].pos_error <= 1e-4
    assert abs(q[0] - q0[0]) < 0.005
    # ...and moves when the hand is asked to go higher than the arm alone can reach
    q, res = run_tracking(tt, tchain, q0, pos + [0.0, 0.0, 0.6], quat, 1500)
    assert q[0] - q0[0] > 0.05


# -------------------------------------------------------------------------------------------- base / torso
def test_omni_base_mapper_limits_velocity_keeping_direction_and_acceleration():
    b = kin.BaseMapper("omni", (1.0, 1.0, 1.4), (0.7, 0.7, 1.0))
    cmd = None
    for _ in range(400):
        cmd = b.step([3.0, 1.5, 0.0], 0.01)
    assert np.allclose(cmd, [1.0, 0.5, 0.0], atol=1e-9)  # scaled by 3: direction kept
    b.reset()
    first = b.step([1.0, 0.0, 1.0], 0.1)
    assert np.allclose(first, [0.07, 0.0, 0.1])  # acceleration limited from rest
    assert b.saturated
    assert np.allclose(b.last_command, first)
    # deceleration is limited too
    prev = b.step([1.0, 0.0, 1.0], 0.1)
    after = b.step([0.0, 0.0, 0.0], 0.1)
    assert np.allclose(prev - after, [0.07, 0.0, 0.1])


def test_diff_base_mapper_refuses_or_rotates_lateral():
    refuse = kin.BaseMapper("diff", (1.0, 0.0, 1.5), (10.0, 10.0, 10.0), lateral="refuse")
    cmd = refuse.step([0.2, 0.3, 0.1], 0.1)
    assert np.allclose(cmd, [0.2, 0.0, 0.1]) and refuse.lateral_refused
    cmd = refuse.step([0.2, 0.0, 0.1], 0.1)
    assert not refuse.lateral_refused
    rotate = kin.BaseMapper("diff", (1.0, 0.0, 1.5), (10.0, 10.0, 10.0), lateral="rotate", lateral_gain=2.0)
    cmd = rotate.step([0.0, 0.3, 0.1], 0.1)
    assert np.allclose(cmd, [0.0, 0.0, 0.7]) and not rotate.lateral_refused
    cmd = rotate.step([0.0, -2.0, 0.0], 1.0)
    assert np.allclose(cmd, [0.0, 0.0, -1.5])  # rotation limited
    assert rotate.kind == "diff" and rotate.lateral == "rotate"
    # Tiago's diff base: +1.0 / -0.2 m/s
    tiago = kin.BaseMapper("diff", (1.0, 0.0, 2.09), (10.0, 10.0, 10.0), max_reverse=0.2)
    assert np.allclose(tiago.step([-1.0, 0.0, 0.0], 1.0), [-0.2, 0.0, 0.0])
    assert np.allclose(tiago.step([1.0, 0.0, 0.0], 1.0), [1.0, 0.0, 0.0])
    assert tiago.max_reverse == 0.2 and rotate.max_reverse == 1.0
    with pytest.raises(ValueError, match="max_reverse must be > 0"):
        kin.BaseMapper("diff", (1.0, 0.0, 2.0), (1, 1, 1), max_reverse=-1.0)


def test_torso_mapper():
    t = kin.TorsoMapper(0.0, 0.35, 0.07)
    assert t.step(0.1, 0.05, 0.1) == pytest.approx(0.107)
    assert t.step(0.1, -0.001, 0.1) == pytest.approx(0.099)
    assert t.step(0.349, 0.05, 1.0) == pytest.approx(0.35)
    assert t.step(0.0, -0.05, 1.0) == 0.0
    assert t.step(0.40, 0.0, 0.1) == pytest.approx(0.393)  # outside: back toward the range at max_vel


# ------------------------------------------------------------------------------------------------- errors
def test_chain_errors_raise_value_error_with_clear_messages():
    u = kin.bundled_urdf("fetch")
    with pytest.raises(ValueError, match="malformed URDF: .*(end tag|MISMATCHED_ELEMENT)"):  # tinyxml2 9 | 10
        kin.Chain("<robot name='x'><link name='a'></robot>", "a", "a")
    with pytest.raises(ValueError, match="malformed URDF: .*root"):
        kin.Chain("<robot name='x'><link name='a'/><link name='b'/></robot>", "a", "b")
    with pytest.raises(ValueError, match="URDF text is empty"):
        kin.Chain("", "a", "b")
    with pytest.raises(ValueError, match="unknown tip link 'hand'"):
        kin.Chain(u, "base_link", "hand")
    with pytest.raises(ValueError, match="unknown base link 'odom'"):
        kin.Chain(u, "odom", "gripper_link")
    with pytest.raises(ValueError, match="'gripper_link' is not an ancestor of link 'base_link'"):
        kin.Chain(u, "gripper_link", "base_link")
    with pytest.raises(ValueError, match=r"malformed URDF: .*Joint \[j\] is of type REVOLUTE but it does not spec"):
        kin.Chain("""<robot name="r"><link name="a"/><link name="b"/>
          <joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint></robot>""", "a", "b")
    with pytest.raises(ValueError, match="floating/planar"):
        kin.Chain("""<robot name="r"><link name="a"/><link name="b"/>
          <joint name="j" type="floating"><parent link="a"/><child link="b"/></joint></robot>""", "a", "b")


def test_vector_errors_raise_value_error():
    chain = kin.chain_for("fetch", "arm")
    with pytest.raises(ValueError, match=r"q \(joint vector of torso_lift_link -> gripper_link\) must have length 7, "
                                         r"got 3"):
        chain.fk([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"q must be a 1-D vector, got an array of shape \(1, 7\)"):
        chain.fk(np.zeros((1, 7)))
    with pytest.raises(ValueError, match="q must be a vector of numbers"):
        chain.fk("abcdefg")
    with pytest.raises(ValueError, match="q is required"):
        chain.fk(None)
    with pytest.raises(ValueError, match="non-finite"):
        chain.jacobian([0, 0, math.nan, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="non-finite"):
        chain.fk_matrix([0, 0, math.inf, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="pos must have length 3"):
        chain.ik([0.5, 0.0], [0, 0, 0, 1])
    with pytest.raises(ValueError, match="unit quaternion"):
        chain.ik([0.5, 0.0, 0.5], [0, 0, 0, 2])
    with pytest.raises(ValueError, match="quat_xyzw .* must have length 4"):
        chain.ik([0.5, 0.0, 0.5], [0, 0, 1])
    with pytest.raises(ValueError, match="seed .* must have length 7"):
        chain.ik([0.5, 0.0, 0.5], [0, 0, 0, 1], seed=np.zeros(6))
    with pytest.raises(ValueError, match="tol must be"):
        chain.ik([0.5, 0.0, 0.5], [0, 0, 0, 1], tol=-1)
    tracker = kin.TrackingIK(chain)
    with pytest.raises(ValueError, match="dt must be a finite positive"):
        tracker.step(chain.nominal, [0.5, 0, 0.5], [0, 0, 0, 1], 0.0)
    with pytest.raises(ValueError, match="target_pos contains a non-finite"):
        tracker.step(chain.nominal, [math.nan, 0, 0.5], [0, 0, 0, 1], 0.01)
    with pytest.raises(ValueError, match="must have length 7, got 8"):
        tracker.step(np.zeros(8), [0.5, 0, 0.5], [0, 0, 0, 1], 0.01)
    with pytest.raises(ValueError, match="target_quat_xyzw must be a 1-D vector"):
        tracker.step(chain.nominal, [0.5, 0, 0.5], [[0, 0, 0, 1]], 0.01)
    with pytest.raises(ValueError, match="weights must have length 7"):
        kin.TrackingIK(chain, weights=[1.0, 2.0])
    with pytest.raises(ValueError, match="weights must all be > 0"):
        kin.TrackingIK(chain, weights=[1, 1, 1, 0, 1, 1, 1])
    with pytest.raises(ValueError, match="posture contains a non-finite"):
        kin.TrackingIK(chain, posture=[0, 0, 0, math.nan, 0, 0, 0])
    with pytest.raises(ValueError, match="damping must be"):
        kin.TrackingIK(chain, damping=-1.0)


def test_mapper_errors_raise_value_error():
    with pytest.raises(ValueError, match="kind must be 'omni' or 'diff'"):
        kin.BaseMapper("tank", (1, 1, 1), (1, 1, 1))
    with pytest.raises(ValueError, match="lateral must be 'refuse' or 'rotate'"):
        kin.BaseMapper("diff", (1, 0, 1), (1, 1, 1), lateral="strafe")
    with pytest.raises(ValueError, match="max_acc must be three positive"):
        kin.BaseMapper("omni", (1, 1, 1), (1, 0, 1))
    with pytest.raises(ValueError, match="max_vel must have length 3"):
        kin.BaseMapper("omni", (1, 1), (1, 1, 1))
    b = kin.BaseMapper("omni", (1, 1, 1), (1, 1, 1))
    with pytest.raises(ValueError, match="twist_xyw contains a non-finite"):
        b.step([math.nan, 0, 0], 0.1)
    with pytest.raises(ValueError, match="dt must be"):
        b.step([0, 0, 0], -0.1)
    assert np.all(b.last_command == 0)  # rejected input did not change the state
    with pytest.raises(ValueError, match="finite lower <= upper"):
        kin.TorsoMapper(0.4, 0.0, 0.1)
    t = kin.TorsoMapper(0.0, 0.4, 0.1)
    with pytest.raises(ValueError, match="torso delta must be finite"):
        t.step(0.1, math.inf, 0.1)


def test_python_helpers_errors():
    with pytest.raises(ValueError, match="unknown robot 'pr2'"):
        kin.bundled_urdf("pr2")
    with pytest.raises(ValueError, match="unknown chain 'left' for robot 'fetch'"):
        kin.chain_for("fetch", "left")


# --------------------------------------------------------------------------------------------- URDF source
def test_urdf_dir_override(tmp_path, monkeypatch):
    (tmp_path / "fetch.urdf").write_text("<robot name='probe'/>")
    monkeypatch.setenv("TELEMOMA_URDF_DIR", str(tmp_path))
    assert kin.bundled_urdf("fetch") == "<robot name='probe'/>"
    with pytest.raises(FileNotFoundError, match="TELEMOMA_URDF_DIR"):
        kin.bundled_urdf("hsr")


def _free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def test_robot_urdf_falls_back_to_bundled_without_master(monkeypatch):
    monkeypatch.delenv("ROS_MASTER_URI", raising=False)
    assert kin.robot_urdf("tiago") == kin.bundled_urdf("tiago")
    monkeypatch.setenv("ROS_MASTER_URI", f"http://127.0.0.1:{_free_port()}")
    t0 = time.perf_counter()
    assert kin.robot_urdf("hsr") == kin.bundled_urdf("hsr")
    assert time.perf_counter() - t0 < 1.5


@pytest.mark.ros
@pytest.mark.skipif(shutil.which("rosmaster") is None, reason="rosmaster (Debian ros-core) not installed")
def test_robot_urdf_prefers_the_parameter_on_a_live_master(monkeypatch, tmp_path):
    import xmlrpc.client

    port = _free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_HOME=str(tmp_path))
    proc = subprocess.Popen(["rosmaster", "--core", "-p", str(port)], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        uri = f"http://127.0.0.1:{port}"
        master = xmlrpc.client.ServerProxy(uri)
        deadline = time.time() + 20
        while True:
            try:
                master.getSystemState("/test")
                break
            except OSError:
                if time.time() > deadline:
                    raise
                time.sleep(0.1)
        monkeypatch.setenv("ROS_MASTER_URI", uri)
        # param absent -> bundled
        assert kin.robot_urdf("fetch") == kin.bundled_urdf("fetch")
        master.setParam("/test", "/robot_description", "<robot name='from_param'/>")
        assert kin.robot_urdf("fetch") == "<robot name='from_param'/>"
        master.setParam("/test", "/other/robot_description", "<robot name='other'/>")
        assert kin.robot_urdf("fetch", param="/other/robot_description") == "<robot name='other'/>"
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def test_bench_cli_small_run(capsys):
    import argparse
    import json

    from telemoma.kinematics import bench

    parser = argparse.ArgumentParser()
    bench.add_arguments(parser)
    assert bench.run(parser.parse_args(["--list", "--robot", "tiago"])) == 0
    assert capsys.readouterr().out.split() == ["left", "right", "left_torso", "right_torso"]
    # the CLI's plumbing, not its speed: a budget (--timeout-ms) no scheduler eats (see BUDGET_MS)
    rc = bench.run(parser.parse_args(["--robot", "fetch", "--chain", "arm", "--queries", "50", "--json",
                                      "--timeout-ms", str(BUDGET_MS)]))
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert (out["robot"], out["chain"], out["dof"], out["queries"]) == ("fetch", "arm", 7, 50)
    assert out["timing"] == "python caller (binding included)" and out["eps"] == 1e-5
    assert set(out["not_run"]) <= {"trac_ik"}  # TRAC-IK runs when pytracik imports, else says why
    for scenario in ("global", "tracking"):
        assert set(out[scenario]) == {"telemoma", "kdl_nr_jl", "kdl_lma", "trac_ik"} - set(out["not_run"])
        for s in out[scenario].values():
            assert set(s) == {"solve_rate", "mean_ms", "median_ms", "p99_ms", "rejected"}
            assert 0 <= s["solve_rate"] <= 100 and s["median_ms"] <= s["p99_ms"]
        assert out[scenario]["telemoma"]["rejected"] == 0  # the independent check accepts every claim
    assert out["global"]["telemoma"]["solve_rate"] >= 96.0  # wall-clock deadline: a busy machine may cost one
    assert out["tracking_ik"]["converged_rate"] == 100.0
    assert bench.run(parser.parse_args(["--robot", "fetch", "--chain", "nope"])) == 2
    assert "unknown chain 'nope'" in capsys.readouterr().err
