"""The per-arm target tracker on the real kinematics (C++ tracking IK on the bundled URDFs), no ROS."""

import numpy as np
import pytest

from telemoma.channel.schema import ArmAction
from telemoma.robots.arm import ArmSettings, ArmTracker

kin = pytest.importorskip("telemoma.kinematics")

# The simulator's "ready" configuration of Tiago's right arm (sim/robots/tiago.yaml).
TIAGO_RIGHT_READY = np.array([0.714, -0.553, 1.769, 2.005, -1.351, -1.048, 0.445])
DT = 0.01


def tiago_tracker(**kw):
    chain = kin.chain_for("tiago", "right")
    ik = kin.TrackingIK(chain, None, TIAGO_RIGHT_READY)
    return chain, ArmTracker("right", chain, ik, ArmSettings(**kw))


def delta(dx=0.0, dy=0.0, dz=0.0, reanchor=False):
    return ArmAction(mode="delta", delta=np.array([dx, dy, dz, 0, 0, 0]), engaged=True, reanchor=reanchor,
                     stamp=1.0, source="test")


def run_ticks(tr, q, actions):
    """Feed actions; the 'robot' follows each command exactly. Returns final q and what was sent."""
    sent = []
    for a in actions:
        out = tr.step(a, q, DT)
        sent.append(out)
        if out is not None:
            q = out.copy()
    return q, sent


def test_five_cm_delta_is_reached_within_half_a_millimetre():
    chain, tr = tiago_tracker()
    q0 = TIAGO_RIGHT_READY.copy()
    p0 = np.asarray(chain.fk(q0)[0])
    actions = [delta(reanchor=True)] + [delta(dx=0.01) for _ in range(5)] + [ArmAction()] * 60
    q, sent = run_ticks(tr, q0, actions)
    p = np.asarray(chain.fk(q)[0])
    assert np.linalg.norm(p - (p0 + [0.05, 0, 0])) < 5e-4
    # Settled, then silent: a hold sends nothing new once the target is reached.
    assert sent[-1] is None and not tr.active


def test_reanchor_restarts_from_the_measured_pose_without_a_jump():
    chain, tr = tiago_tracker()
    q0 = TIAGO_RIGHT_READY.copy()
    run_ticks(tr, q0, [delta(reanchor=True)] + [delta(dz=0.01)] * 3 + [ArmAction()] * 60)
    # Someone else moved the arm meanwhile; re-engaging must start from where it really is.
    q_moved = q0 + np.array([0.1, 0.0, 0.0, -0.1, 0.0, 0.0, 0.0])
    out = tr.step(delta(reanchor=True), q_moved, DT)
    assert out is not None and np.max(np.abs(out - q_moved)) < 1e-3
    assert np.linalg.norm(tr.target_pos - np.asarray(chain.fk(q_moved)[0])) < 1e-9


def test_an_unreachable_target_is_pulled_back_and_letting_go_stops_the_arm():
    chain, tr = tiago_tracker(max_lead_m=0.03)
    q = TIAGO_RIGHT_READY.copy()
    actions = [delta(reanchor=True)] + [delta(dx=0.01)] * 300  # 3 m forward: far out of reach
    q, _ = run_ticks(tr, q, actions)
    reached = np.asarray(chain.fk(q)[0])
    assert np.linalg.norm(tr.target_pos - reached) <= 0.03 + 1e-6
    assert tr.pullbacks > 0
    # Let go: the arm converges on the held target within the settle time and then stops.
    q_hold, sent = run_ticks(tr, q, [ArmAction()] * 100)
    assert sent[-1] is None
    assert np.linalg.norm(np.asarray(chain.fk(q_hold)[0]) - reached) < 0.031


def test_hold_never_resends_old_deltas():
    chain, tr = tiago_tracker()
    q = TIAGO_RIGHT_READY.copy()
    q, _ = run_ticks(tr, q, [delta(reanchor=True)] + [delta(dy=0.01)] * 2 + [ArmAction()] * 80)
    p_end = np.asarray(chain.fk(q)[0])
    assert tr.step(ArmAction(), q, DT) is None
    # A new engage starts from here: the old deltas are not applied again.
    q2, _ = run_ticks(tr, q, [delta(reanchor=True)] + [ArmAction()] * 30)
    assert np.linalg.norm(np.asarray(chain.fk(q2)[0]) - p_end) < 1e-3


def test_a_controller_that_does_not_follow_is_resynced_not_run_away_from():
    chain, tr = tiago_tracker()
    q_stuck = TIAGO_RIGHT_READY.copy()
    tr.step(delta(reanchor=True), q_stuck, DT)
    for _ in range(200):  # the robot never moves; commands must stay near the measured joints
        out = tr.step(delta(dx=0.005), q_stuck, DT)
        assert out is not None and np.max(np.abs(out - q_stuck)) < 0.35 + 0.1
    assert tr.resyncs > 0


def test_joint_commands_of_the_wrong_length_are_ignored():
    _, tr = tiago_tracker()
    q = TIAGO_RIGHT_READY.copy()
    tr.step(delta(reanchor=True), q, DT)
    bad = ArmAction(mode="joints", joints=np.zeros(5), engaged=True)
    assert tr.step(bad, q, DT) is None
    good = ArmAction(mode="joints", joints=np.full(7, 10.0), engaged=True)  # out of limits: clipped
    out = tr.step(good, q, DT)
    assert out is not None and np.all(out <= np.asarray(tr.upper) + 1e-12)


def test_hsr_whole_body_moves_the_base_for_a_target_beyond_the_arm():
    chain = kin.chain_for("hsr", "whole_body")
    q = np.array([0.0, 0.0, 0.0, 0.2, -0.6, 0.0, -0.95, 0.0])
    ik = kin.TrackingIK(chain, kin.default_weights(chain), q)
    tr = ArmTracker("right", chain, ik, ArmSettings())
    p0 = np.asarray(chain.fk(q)[0])
    tr.step(delta(reanchor=True), q, DT)
    base_x = 0.0
    for _ in range(150):
        out = tr.step(delta(dx=0.004), q, DT)
        assert out is not None and np.all(out[:3] == 0.0)  # the virtual base restarts at zero each tick
        base_x += tr.base_twist[0] * DT
        q = out
    # The base carried part of the 0.6 m reach forward; the rest is arm motion.
    p = np.asarray(chain.fk(q)[0])
    assert base_x > 0.05
    assert p[0] - p0[0] + base_x > 0.3


@pytest.mark.parametrize("bad", [[np.nan, 0, 0, 0, 0, 0], [0, 0, 0, 0, np.inf, 0], [0, 0, 0, -np.inf, np.nan, 0]])
def test_a_non_finite_delta_from_any_caller_moves_nothing(bad, caplog):
    """The channel validates samples; the tracker still refuses a non-finite delta handed to it directly
    (ArmAction is not validated): nothing is sent and the target does not move."""
    _, tr = tiago_tracker()
    q = TIAGO_RIGHT_READY.copy()
    q, _ = run_ticks(tr, q, [delta(0.001, reanchor=True)])
    target = tr.target_pos.copy()
    a = ArmAction(mode="delta", delta=np.array(bad, dtype=float), engaged=True, stamp=1.0, source="test")
    assert tr.step(a, q, DT) is None
    assert np.array_equal(tr.target_pos, target) and np.isfinite(tr.q_ref).all()
    assert "non-finite delta" in caplog.text
