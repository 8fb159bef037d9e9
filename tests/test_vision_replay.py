"""A recorded vision keypoint stream (tests/data/vision_session.bag, made by make_vision_bag.py)
replays through the real VisionDevice into the real Channel and reproduces the known commands."""

import json
import os
import time
from typing import Dict, List, Tuple

import numpy as np
import pytest

from telemoma.channel.consolidate import Channel
from telemoma.channel.schema import ArmCommand, BaseCommand, Observation, TorsoCommand
from telemoma.devices.replay import read_bag, start_device
from telemoma.devices.vision.device import VisionDevice
from telemoma.robots.profile import load_profile

BAG = os.path.join(os.path.dirname(__file__), "data", "vision_session.bag")
PARTS = ["left_arm", "right_arm", "left_gripper", "right_gripper", "base", "torso"]
RATE = 2.0  # replay twice as fast: filters and countdown run on the recorded stamps


def expected() -> Dict[str, object]:
    msgs = read_bag(BAG, {"/telemoma/expected/vision": "std_msgs/String"})
    return json.loads(msgs[0][1].data)


def replay(torso_obs: object = None) -> Tuple[List[object], List[Tuple[float, object]], Dict[str, object]]:
    exp = expected()
    ch = Channel(load_profile("tiago"), rate_hz=100.0)
    samples: List[object] = []

    def emit(s: object) -> None:
        samples.append(s)
        ch.submit(s)  # type: ignore[arg-type]

    obs = (lambda: Observation(stamp=0.0, torso=torso_obs)) if torso_obs is not None else None
    params = dict(exp["device_params"], source="bag", bag=BAG, rate=RATE)  # type: ignore[arg-type]
    dev = VisionDevice("cam", PARTS, params, emit, obs)
    rep = start_device(dev)
    assert rep is not None
    t0 = time.monotonic()
    actions = []
    while not rep.finished.is_set():
        actions.append(((time.monotonic() - t0) * RATE, ch.consolidate()))
        time.sleep(0.01)
    rep.stop()
    return samples, actions, exp


@pytest.fixture(scope="module")
def session():
    return replay()


def test_arms_follow_the_recorded_hands(session):
    samples, actions, exp = session
    for side in ("left", "right"):
        total = sum((a.arms[side].delta[:3] for _, a in actions if a.arms[side].engaged), np.zeros(3))
        # tolerance: the hip frame the hands are measured in keeps up to a third of its backlash band
        # (5 mm) after the operator stepped and crouched
        assert total == pytest.approx(exp["arm_total_m"][side], abs=0.01)  # type: ignore[index]
        dev_total = sum((s.delta[:3] for s in samples if isinstance(s, ArmCommand) and s.side == side and s.engaged),
                        np.zeros(3))
        assert dev_total == pytest.approx(exp["arm_total_m"][side], abs=0.008)  # type: ignore[index]


def test_base_drives_forward_only_while_stepped(session):
    _, actions, exp = session
    lo, hi = exp["base_step_window_s"]  # type: ignore[misc]
    during = [a.base[0] for t, a in actions if lo + 0.4 < t < hi - 0.1]
    before = [a.base[0] for t, a in actions if 1.0 < t < lo - 0.1]
    after = [a.base[0] for t, a in actions if hi + 0.5 < t < 5.4]
    assert during and before and after
    assert np.median(during) == pytest.approx(exp["base_vx_while_stepped"], abs=0.02)
    assert max(abs(v) for v in before + after) < 1e-9
    assert all(abs(a.base[1]) < 1e-9 and abs(a.base[2]) < 1e-9 for _, a in actions)


def test_torso_and_grippers(session):
    samples, actions, exp = session
    dz = sum(s.delta for s in samples if isinstance(s, TorsoCommand))
    assert dz == pytest.approx(exp["torso_total_m"], abs=0.005)
    last = [a for _, a in actions if a.grippers["left"] is not None][-1]
    assert last.grippers == exp["gripper_final"]


def test_torso_height_mode_with_the_robots_torso():
    samples, actions, exp = replay(torso_obs=0.2)
    heights = [s.height for s in samples if isinstance(s, TorsoCommand)]
    assert heights[-1] == pytest.approx(0.2 + exp["torso_total_m"], abs=0.005)  # type: ignore[operator]
    assert [a.torso_height for _, a in actions if a.torso_height is not None][-1] == pytest.approx(0.13, abs=0.005)


def test_before_the_reference_nothing_moves(session):
    samples, _, _ = session
    early = [s for s in samples if isinstance(s, (BaseCommand, ArmCommand))][:20]
    assert all(np.allclose(s.twist, 0) for s in early if isinstance(s, BaseCommand))
    assert not any(s.engaged for s in early if isinstance(s, ArmCommand))
