"""Depth lifting, the raw keypoint message, image decoding, parameters and camera errors."""

import math
import os

import numpy as np
import pytest

from telemoma.devices.base import DeviceError
from telemoma.devices.vision import rawmsg
from telemoma.devices.vision.camera import CameraError, Intrinsics, open_source
from telemoma.devices.vision.depth import DepthParams, lift, sample_depth
from telemoma.devices.vision.device import VisionDevice
from telemoma.devices.vision.filesource import constant_depth
from telemoma.devices.vision.filters import OneEuroFilter
from telemoma.devices.vision.params import ParamsError, vision_params
from telemoma.devices.vision.rosimage import decode_compressed, decode_image
from telemoma.devices.vision.synthetic import HandPose, OperatorPose, Scene, angle_axis_quat

P = DepthParams()


def test_depth_median_rejects_holes_and_outliers():
    d = np.full((100, 100), 2.0, dtype=np.float32)
    d[48:52, 48:52] = 0.0  # holes
    d[50, 46:49] = 5.5  # background leaking in
    d[47, 47] = np.nan
    assert sample_depth(d, 50, 50, P) == pytest.approx(2.0)
    d[:, :] = 0.0
    assert math.isnan(sample_depth(d, 50, 50, P))  # nothing valid: unknown, not a guess
    assert math.isnan(sample_depth(d, 500, 50, P))  # outside the image
    assert math.isnan(sample_depth(d, float("nan"), 50, P))


def test_lift_recovers_the_synthetic_body():
    scene = Scene()
    up = angle_axis_quat((0, 1, 0), -math.pi / 2)  # fingers up, palms towards the camera
    pose = OperatorPose(hands={"left": HandPose((0.3, 0.2, 0.3), up), "right": HandPose((0.3, -0.2, 0.3), up)})
    truth = scene.keypoints(pose)
    depth = scene.depth_image(truth)
    kp = scene.keypoints(pose)
    kp.pose_xyz[:] = np.nan
    lift(kp, depth, scene.intrinsics)
    for i in (11, 12, 23, 24):  # (feet landmarks overlap each other in the synthetic depth image)
        assert kp.pose_xyz[i] == pytest.approx(truth.pose_xyz[i], abs=0.01)
    for side in ("left", "right"):
        assert kp.hands[side].xyz is not None
        assert kp.hands[side].xyz.mean(axis=0) == pytest.approx(truth.hands[side].xyz.mean(axis=0), abs=0.02)
    lift(kp, None, scene.intrinsics)  # no depth: nothing 3-D
    assert np.all(np.isnan(kp.pose_xyz)) and all(h.xyz is None for h in kp.hands.values())
    with pytest.raises(ValueError, match="does not match"):
        lift(kp, np.zeros((10, 10), np.float32), scene.intrinsics)


def test_keypoint_message_round_trip_and_hostile_messages():
    scene = Scene()
    kp = scene.keypoints(OperatorPose())
    kp.pose_xyz[0] = np.nan  # unknown depth is carried as NaN
    msg = rawmsg.encode(kp, 1234.5, "cam")
    back, t, frame = rawmsg.decode(msg)
    assert t == pytest.approx(1234.5) and frame == "cam"
    assert np.allclose(back.pose_xyz[1:], kp.pose_xyz[1:]) and np.isnan(back.pose_xyz[0, 0])
    assert np.allclose(back.pose_vis, kp.pose_vis, atol=1e-6)
    assert set(back.hands) == {"left", "right"}
    bad = rawmsg.encode(kp, 1.0, "cam")
    bad.markers[0].points = bad.markers[0].points[:10]
    with pytest.raises(rawmsg.RawMessageError, match="10 points"):
        rawmsg.decode(bad)
    bad = rawmsg.encode(kp, 1.0, "cam")
    bad.markers[1].points[3].x = float("inf")
    with pytest.raises(rawmsg.RawMessageError, match="non-finite"):
        rawmsg.decode(bad)
    bad = rawmsg.encode(kp, 1.0, "cam")
    bad.markers[0].colors[2].a = 7.0
    with pytest.raises(rawmsg.RawMessageError, match="visibilities"):
        rawmsg.decode(bad)
    bad = rawmsg.encode(kp, 1.0, "cam")
    bad.markers.append(bad.markers[0])
    with pytest.raises(rawmsg.RawMessageError, match="twice"):
        rawmsg.decode(bad)
    empty, _, _ = rawmsg.decode(rawmsg.encode(type(kp)(), 1.0, "cam"))
    assert not empty.person


def test_device_holds_on_hostile_and_empty_messages():
    got = []
    dev = VisionDevice("cam", ["left_arm", "right_arm", "base"], {}, got.append)
    bad = rawmsg.encode(Scene().keypoints(OperatorPose()), 1.0, "cam")
    bad.markers[0].points = []
    dev.handle_raw("keypoints", bad, 100.0)
    dev.handle_raw("keypoints", object(), 100.0)  # not even a MarkerArray
    assert dev.rejected == 2
    assert got and all(getattr(s, "engaged", False) is False for s in got if hasattr(s, "engaged"))
    assert all(np.allclose(s.twist, 0) for s in got if hasattr(s, "twist"))
    with pytest.raises(DeviceError, match="unknown raw topic"):
        dev.handle_raw("nope", None, 1.0)


def test_image_decoding():
    from sensor_msgs.msg import CompressedImage, Image

    rgb = np.random.default_rng(0).integers(0, 255, (4, 5, 3), dtype=np.uint8)
    m = Image(height=4, width=5, encoding="bgr8", step=15, data=rgb[:, :, ::-1].tobytes())
    assert np.array_equal(decode_image(m), rgb)
    mm = np.array([[1000, 0], [2500, 65535]], dtype=np.uint16)
    m = Image(height=2, width=2, encoding="16UC1", step=4, data=mm.tobytes())
    assert decode_image(m) == pytest.approx(mm.astype(np.float32) / 1000)
    m = Image(height=2, width=2, encoding="32FC1", step=8, data=np.array([[1.5, 2], [0, 3]], np.float32).tobytes())
    assert decode_image(m)[0, 0] == pytest.approx(1.5)
    with pytest.raises(CameraError, match="bytes"):
        decode_image(Image(height=480, width=640, encoding="rgb8", step=1920, data=b"\0" * 10))
    with pytest.raises(CameraError, match="encoding"):
        decode_image(Image(height=1, width=1, encoding="yuv422", step=2, data=b"\0\0"))
    with pytest.raises(CameraError, match="pixels"):
        decode_image(Image(height=100000, width=1, encoding="mono8", step=1, data=b""))
    import cv2

    ok, png = cv2.imencode(".png", mm)
    m = CompressedImage(format="16UC1; compressedDepth png", data=b"\0" * 12 + png.tobytes())
    assert decode_compressed(m, depth=True) == pytest.approx(mm.astype(np.float32) / 1000)
    with pytest.raises(CameraError, match="cannot decode"):
        decode_compressed(CompressedImage(format="jpeg", data=b"not a jpeg"))


def test_params_are_validated():
    with pytest.raises(ParamsError, match="unknown parameter 'camra'"):
        vision_params({"camra": "realsense"})
    with pytest.raises(ParamsError, match="mapping: unknown key 'base_gian'"):
        vision_params({"mapping": {"base_gian": 1.0}})
    with pytest.raises(ParamsError, match="base_gain"):
        vision_params({"mapping": {"base_gain": -1.0}})
    with pytest.raises(ParamsError, match="finite number"):
        vision_params({"mapping": {"arm_gain": float("nan")}})
    with pytest.raises(ParamsError, match="grip_close < grip_open"):
        vision_params({"mapping": {"grip_close": 0.7}})
    with pytest.raises(DeviceError, match="model_complexity"):
        VisionDevice("cam", ["base"], {"model_complexity": 5}, lambda s: None)
    p = vision_params({"camera": "ros:/cam", "mapping": {"arm_gain": 2}, "filter": {"enabled": False}})
    assert p.mapping.arm_gain == 2.0 and not p.filter.enabled and p.camera == "ros:/cam"


def test_missing_cameras_say_what_was_tried():
    with pytest.raises(CameraError, match="realsense.*no RealSense camera found.*libusb"):
        open_source("realsense").start()
    with pytest.raises(CameraError, match="file:/nonexistent.mp4.*does not exist"):
        open_source("file:/nonexistent.mp4").start()
    with pytest.raises(CameraError, match="bag:/nonexistent.bag"):
        open_source("bag:/nonexistent.bag").start()
    dev = VisionDevice("cam", ["base"], {"camera": "realsense"}, lambda s: None)
    with pytest.raises(DeviceError, match="vision device cam: camera source 'realsense'"):
        dev.start()
    with pytest.raises(CameraError, match="constant depth"):
        constant_depth(-1.0, 4, 4)


def test_one_euro_filter_follows_steps_and_smooths_noise():
    rng = np.random.default_rng(0)
    still = OneEuroFilter(1.0, 0.0)
    xs = [still(np.array([rng.normal(0, 0.005)]), i / 30) for i in range(300)]
    assert np.std(xs[30:]) < 0.5 * 0.005
    # speed raises the cut-off: on a ramp, beta > 0 lags less than the plain low-pass
    lag = {}
    for beta in (0.0, 40.0):
        f = OneEuroFilter(1.0, beta)
        ys = [f(np.array([0.5 * i / 30]), i / 30)[0] for i in range(60)]
        lag[beta] = 0.5 * 59 / 30 - ys[-1]
    assert lag[40.0] < 0.3 * lag[0.0]
    f = OneEuroFilter(0.5, 40.0)
    for i in range(300, 330):
        y = f(np.array([0.2]), i / 30)
    assert y[0] == pytest.approx(0.2, abs=0.005)  # a 20 cm step is followed within a second
    assert f(np.array([0.3]), 329 / 30)[0] == pytest.approx(y[0])  # repeated stamp: no change


def test_intrinsics_validation():
    with pytest.raises(CameraError):
        Intrinsics(0.0, 1.0, 0.0, 0.0, 10, 10)
    k = Intrinsics.from_fov(640, 480, 69.0)
    assert k.fx == pytest.approx(320 / math.tan(math.radians(34.5)))


def test_shipped_configs_have_valid_vision_params():
    import glob

    from telemoma.channel.assignment import load_assignment
    from telemoma.paths import configs_dir

    seen = 0
    for path in sorted(glob.glob(os.path.join(configs_dir(), "*.yaml"))):
        for spec in load_assignment(path).devices.values():
            if spec.kind == "vision":
                vision_params(spec.params, spec.name)
                seen += 1
    assert seen >= 4


def test_teleop_dry_run_replays_the_vision_bag(tmp_path, procs):
    bag = os.path.join(os.path.dirname(__file__), "data", "vision_session.bag")
    cfg = tmp_path / "vision_bag.yaml"
    cfg.write_text("description: the recorded vision session\ndevices:\n  cam:\n    type: vision\n"
                   "    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso]\n"
                   f"    params: {{source: bag, bag: {bag}, rate: 2.0, reference: {{countdown_s: 0.5}}}}\n")
    p = procs.telemoma("teleop", "--robot", "tiago", "--config", str(cfg), "--dry-run", "--duration", "3")
    out, _ = p.communicate(timeout=60)
    assert p.returncode == 0, out[-3000:]
    assert "reference pose taken" in out and "right hand tracked: right arm engaged" in out


def test_overlay_draws_skeleton_hands_and_state():
    from telemoma.devices.vision.mapping import MapperStatus
    from telemoma.devices.vision.overlay import draw_overlay, image_msg

    scene = Scene()
    kp = scene.keypoints(OperatorPose())
    blank = np.zeros((480, 640, 3), np.uint8)
    st = MapperStatus(reference="ready", engaged={"left": True, "right": False})
    img = draw_overlay(blank, kp, st)
    assert img.shape == blank.shape and not np.shares_memory(img, blank) and blank.max() == 0
    u, v = (kp.hands["left"].uvz[9, :2] * (640, 480)).astype(int)
    patch = img[v - 3:v + 4, u - 3:u + 4].reshape(-1, 3)
    assert any(p[1] > 150 and p[0] < 120 for p in patch)  # the engaged hand is drawn green
    none = draw_overlay(blank, None, None)
    assert none[:40, :200].max() > 0  # "no person" text
    msg = image_msg(img, 12.5, "cam")
    assert (msg.width, msg.height, msg.encoding, len(msg.data)) == (640, 480, "rgb8", 640 * 480 * 3)
