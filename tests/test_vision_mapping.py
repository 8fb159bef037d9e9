"""Geometry of the vision mapping on synthetic operators with known answers (no MediaPipe needed)."""

import math
from typing import Dict, List, Optional

import numpy as np
import pytest

from telemoma.channel.schema import ArmCommand, BaseCommand, GripperCommand, TorsoCommand
from telemoma.devices.vision.body import body_state
from telemoma.devices.vision.mapping import BodyMapper
from telemoma.devices.vision.params import FilterParams, MappingParams, ReferenceParams
from telemoma.devices.vision.synthetic import HandPose, OperatorPose, Scene, angle_axis_quat

FPS = 30.0
SCENE = Scene()


def mapper(filt: bool = False, **mapping: object) -> BodyMapper:
    return BodyMapper("cam", MappingParams(**mapping), FilterParams(enabled=filt), ReferenceParams(countdown_s=0.5))


def run(m: BodyMapper, poses: List[OperatorPose], t0: float = 0.0) -> List[List[object]]:
    out = []
    for i, pose in enumerate(poses):
        kp = SCENE.keypoints(pose)
        t = t0 + i / FPS
        out.append(m.step(body_state(kp), kp, t, stamp=1000.0 + t))
    return out


def of(frame: List[object], kind: type, side: Optional[str] = None) -> List[object]:
    return [s for s in frame if isinstance(s, kind) and (side is None or getattr(s, "side", None) == side)]


def ready(m: BodyMapper, pose: Optional[OperatorPose] = None) -> None:
    run(m, [pose or OperatorPose()] * 20)
    assert m.capture.state == "ready"


def hand_poses(left: Dict[str, object], right: Dict[str, object], **kw: object) -> OperatorPose:
    return OperatorPose(hands={"left": HandPose(**left), "right": HandPose(**right)}, **kw)  # type: ignore[arg-type]


def arm_sum(frames: List[List[object]], side: str) -> np.ndarray:
    total = np.zeros(6)
    for f in frames:
        for c in of(f, ArmCommand, side):
            if c.engaged:
                total += c.delta
    return total


def test_no_motion_before_the_reference_is_taken():
    m = mapper()
    frames = run(m, [OperatorPose(forward=0.3)] * 5)  # countdown still running
    assert m.capture.state == "countdown"
    for f in frames:
        assert np.allclose(of(f, BaseCommand)[0].twist, 0.0)
        assert all(not c.engaged for c in of(f, ArmCommand))


def test_hip_forward_gives_forward_base_command():
    m = mapper(base_gain=1.0, base_dead_zone_m=0.1)
    ready(m)
    b = of(run(m, [OperatorPose(forward=0.3)])[0], BaseCommand)[0]
    assert b.twist[0] == pytest.approx(0.2, abs=1e-6)  # gain * (0.3 - dead zone)
    assert abs(b.twist[1]) < 1e-9 and abs(b.twist[2]) < 1e-9
    back = of(run(m, [OperatorPose(forward=-0.25)])[0], BaseCommand)[0]
    assert back.twist[0] == pytest.approx(-0.15, abs=1e-6)
    inside = of(run(m, [OperatorPose(forward=0.05, left=0.05)])[0], BaseCommand)[0]
    assert np.allclose(inside.twist, 0.0)  # dead zone
    far = of(run(m, [OperatorPose(forward=1.5)])[0], BaseCommand)[0]
    assert far.twist[0] == pytest.approx(0.3)  # capped at base_max_vel


def test_sideways_and_yaw_drive_vy_and_wz():
    m = mapper(yaw_gain=1.0, yaw_dead_zone_rad=0.25)
    ready(m)
    b = of(run(m, [OperatorPose(left=0.3)])[0], BaseCommand)[0]
    assert b.twist[1] == pytest.approx(0.2, abs=1e-6) and abs(b.twist[0]) < 1e-9
    b = of(run(m, [OperatorPose(yaw=0.5)])[0], BaseCommand)[0]
    assert b.twist[2] == pytest.approx(0.25, abs=1e-6)  # turned left -> turn left
    b = of(run(m, [OperatorPose(yaw=-0.5)])[0], BaseCommand)[0]
    assert b.twist[2] == pytest.approx(-0.25, abs=1e-6)
    lat = mapper(lateral=False)
    ready(lat)
    assert of(run(lat, [OperatorPose(left=0.3)])[0], BaseCommand)[0].twist[1] == 0.0


def test_hand_moved_5cm_gives_5cm_ee_delta_times_gain():
    for gain in (1.0, 1.5):
        m = mapper(arm_gain=gain)
        ready(m)
        start = {"position": (0.3, 0.2, 0.3)}
        # the right hand rises 5 cm over 10 frames; the left one stays
        poses = [hand_poses(start, {"position": (0.3, -0.2, 0.3 + 0.005 * k)}) for k in range(11)]
        frames = run(m, poses)
        right, left = arm_sum(frames, "right"), arm_sum(frames, "left")
        assert right[:3] == pytest.approx([0.0, 0.0, 0.05 * gain], abs=1e-6)
        assert np.allclose(left, 0.0, atol=1e-9)
        assert np.allclose(right[3:], 0.0, atol=1e-6)


def test_hand_directions_follow_the_operator():
    """Operator facing the camera: towards the camera = robot forward (+x), operator's left = +y."""
    m = mapper()
    ready(m)
    frames = run(m, [hand_poses({"position": (0.3 + 0.01 * k, 0.2 + 0.005 * k, 0.3)}, {"position": (0.3, -0.2, 0.3)})
                     for k in range(5)])
    d = arm_sum(frames, "left")
    assert d[:3] == pytest.approx([0.04, 0.02, 0.0], abs=1e-6)


def test_hand_relative_to_hips_ignores_walking_and_turning():
    m = mapper()
    ready(m)
    frames = run(m, [OperatorPose(forward=0.02 * k, yaw=0.03 * k) for k in range(10)])
    # the hands moved 0.18 m and swung through 0.27 rad with the body; the arms only see the hip
    # frame's backlash (arm_frame_band_m + lever * arm_frame_band_rad)
    bound = m.p.arm_frame_band_m * math.sqrt(3) + 0.5 * m.p.arm_frame_band_rad
    for side in ("left", "right"):
        assert np.linalg.norm(arm_sum(frames, side)[:3]) < bound
        assert np.linalg.norm(arm_sum(frames, side)[:3]) < 0.2 * 0.18
    # standing still afterwards, the offset the backlash left settles to within a third of the band
    still = run(m, [OperatorPose(forward=0.18, yaw=0.27)] * 90, t0=10 / FPS)
    for side in ("left", "right"):
        assert np.linalg.norm((arm_sum(frames, side) + arm_sum(still, side))[:3]) < bound / 3 + 1e-6


def test_palm_rotation_gives_rotation_delta():
    m = mapper()
    ready(m)
    frames = run(m, [hand_poses({"position": (0.3, 0.2, 0.3)},
                                {"position": (0.3, -0.2, 0.3), "orientation": angle_axis_quat((0, 0, 1), 0.05 * k)})
                     for k in range(7)])
    d = arm_sum(frames, "right")
    assert d[3:] == pytest.approx([0.0, 0.0, 0.3], abs=1e-6)


def test_arm_engaged_only_while_hand_tracked_and_reanchors():
    m = mapper()
    ready(m)
    gone = OperatorPose(hands={"left": HandPose((0.3, 0.2, 0.3)), "right": None})
    back = hand_poses({"position": (0.3, 0.2, 0.3)}, {"position": (0.4, -0.1, 0.5)})  # reappears elsewhere
    frames = run(m, [OperatorPose(), gone, gone, back, back])
    eng = [of(f, ArmCommand, "right")[0].engaged for f in frames]
    assert eng == [True, False, False, True, True]
    assert np.allclose(of(frames[3], ArmCommand, "right")[0].delta, 0.0)  # re-anchored: no jump
    assert of(frames[1], ArmCommand, "left")[0].engaged


def test_a_jump_is_a_glitch_not_motion():
    m = mapper(max_hand_step_m=0.15)
    ready(m)
    frames = run(m, [OperatorPose(), hand_poses({"position": (0.3, 0.2, 0.3)}, {"position": (0.3, 0.2, 0.3)})])
    c = of(frames[1], ArmCommand, "right")[0]
    assert not c.engaged and np.allclose(c.delta, 0.0)


def test_crouch_lowers_the_torso_delta_mode():
    m = mapper(torso_gain=1.0, torso_dead_zone_m=0.03)
    ready(m)
    frames = run(m, [OperatorPose(crouch=0.01 * k) for k in range(11)])
    total = sum(c.delta for f in frames for c in of(f, TorsoCommand))
    assert total == pytest.approx(-(0.10 - 0.03), abs=1e-6)
    up = run(m, [OperatorPose(crouch=0.0)])
    assert sum(c.delta for c in of(up[0], TorsoCommand)) == pytest.approx(0.07, abs=1e-6)


def test_crouch_lowers_the_torso_height_mode():
    m = mapper()
    m.torso_position = 0.2  # the robot's torso when the reference is taken
    ready(m)
    t = of(run(m, [OperatorPose(crouch=0.1)])[0], TorsoCommand)[0]
    assert t.height == pytest.approx(0.2 - 0.07, abs=1e-6)
    t = of(run(m, [OperatorPose(crouch=0.0)])[0], TorsoCommand)[0]
    assert t.height == pytest.approx(0.2, abs=1e-9)


def test_pinch_closes_the_gripper_with_hysteresis():
    m = mapper(grip_close=0.35, grip_open=0.6)
    ready(m)
    # ratio = pinch / 0.09 m palm length
    ratios = [0.9, 0.5, 0.3, 0.5, 0.4, 0.7, 0.5]
    frames = run(m, [hand_poses({"position": (0.3, 0.2, 0.3), "pinch_m": r * 0.09}, {"position": (0.3, -0.2, 0.3)})
                     for r in ratios])
    openings = [of(f, GripperCommand, "left")[0].opening for f in frames]
    assert openings == [1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0]
    assert all(of(f, GripperCommand, "right")[0].opening == 1.0 for f in frames)


def test_nan_landmarks_and_missing_depth_hold():
    m = mapper()
    ready(m, OperatorPose())
    kp = SCENE.keypoints(OperatorPose(forward=0.4))
    kp.pose_xyz[:] = np.nan  # no depth anywhere
    for h in kp.hands.values():
        h.xyz = None
    out = m.step(body_state(kp), kp, 10.0, 2000.0)
    assert np.allclose(of(out, BaseCommand)[0].twist, 0.0)
    assert all(not c.engaged for c in of(out, ArmCommand))
    assert not of(out, TorsoCommand) and not of(out, GripperCommand)
    kp = SCENE.keypoints(OperatorPose(forward=0.4))
    kp.pose_xyz[23] = (np.nan, 1.0, np.inf)  # one hip broken
    out = m.step(body_state(kp), kp, 10.1, 2000.1)
    assert np.allclose(of(out, BaseCommand)[0].twist, 0.0)


def test_countdown_restarts_when_the_operator_moves_and_gesture_retakes():
    m = BodyMapper("cam", MappingParams(), FilterParams(enabled=False), ReferenceParams(countdown_s=1.0, gesture_s=0.5))
    poses = [OperatorPose(forward=0.0)] * 20 + [OperatorPose(forward=0.2)] * 20
    run(m, poses)
    assert m.capture.state == "countdown"  # the step at frame 20 restarted it; 20 frames < 1 s
    run(m, [OperatorPose(forward=0.2)] * 12, t0=40 / FPS)
    assert m.capture.state == "ready"
    assert m.capture.reference.hip_center[0] == pytest.approx(-2.5 + 0.2)
    run(m, [OperatorPose(forward=0.2, hands_up=True)] * 20, t0=60 / FPS)
    assert m.capture.state != "ready" and m.capture.captures == 1
    f = run(m, [OperatorPose(forward=0.6)], t0=81 / FPS)[0]
    assert np.allclose(of(f, BaseCommand)[0].twist, 0.0)


def test_filter_cuts_jitter_of_the_commanded_ee_position():
    rng = np.random.default_rng(1)
    res = {}
    for filt in (False, True):
        m = mapper(filt=filt)
        ready(m)
        pos = [np.zeros(3)]
        for i in range(150):
            kp = SCENE.keypoints(OperatorPose())
            from telemoma.devices.vision.synthetic import still_noise

            kp = still_noise(kp, rng, 0.004)
            out = m.step(body_state(kp), kp, 1.0 + i / FPS, 2000.0 + i / FPS)
            c = of(out, ArmCommand, "right")[0]
            pos.append(pos[-1] + (c.delta[:3] if c.engaged else 0.0))
        res[filt] = float(np.linalg.norm(np.std(np.array(pos[30:]), axis=0)))
    assert res[True] < 0.5 * res[False]


def test_yaw_across_pi_does_not_spin():
    m = mapper()
    ready(m, OperatorPose(yaw=math.pi - 0.05))
    b = of(run(m, [OperatorPose(yaw=-math.pi + 0.05)])[0], BaseCommand)[0]
    assert abs(b.twist[2]) < 1e-9  # 0.1 rad apart, inside the dead zone, not 2 pi - 0.1


def test_a_delta_beyond_the_schema_bounds_releases_the_arm():
    m = mapper(arm_gain=5.0)  # 5 x a 12 cm jump = 0.6 m > the channel's 0.5 m sanity bound
    ready(m)
    frames = run(m, [OperatorPose(), hand_poses({"position": (0.3, 0.2, 0.3)}, {"position": (0.3, -0.2, 0.42)})])
    c = of(frames[1], ArmCommand, "right")[0]
    assert not c.engaged and np.allclose(c.delta, 0.0)
    assert of(frames[1], ArmCommand, "left")[0].engaged
