"""Real MediaPipe holistic on real photographs bundled by dependencies (scikit-image), the CLI, and
the live device on a camera file and on ROS image topics. Each holistic graph costs ~1 s to build,
so these tests share them where they can."""

import json
import os
import subprocess
import sys
import time

import cv2
import numpy as np
import pytest
import skimage.data

from conftest import VENV_BIN, wait_for
from telemoma.devices.vision.body import R_OP_CAM, body_state
from telemoma.devices.vision.camera import Intrinsics
from telemoma.devices.vision.depth import lift
from telemoma.devices.vision.filesource import letterbox
from telemoma.devices.vision.landmarks import POSE
from telemoma.devices.vision.mapping import BodyMapper
from telemoma.devices.vision.tracker import HolisticTracker

TELEMOMA = os.path.join(VENV_BIN, "telemoma")
PLANE_M = 1.5


@pytest.fixture(scope="module")
def photos(tmp_path_factory):
    d = tmp_path_factory.mktemp("photos")
    out = {}
    for name, img in (("astronaut", letterbox(skimage.data.astronaut())), ("coffee", skimage.data.coffee())):
        path = str(d / f"{name}.png")
        cv2.imwrite(path, cv2.cvtColor(img, cv2.COLOR_RGB2BGR))
        out[name] = path
    depth = str(d / "plane.png")
    cv2.imwrite(depth, np.full((480, 640), int(PLANE_M * 1000), np.uint16))
    out["depth"] = depth
    bad = d / "broken.png"
    bad.write_bytes(b"\x89PNG not really")
    out["broken"] = str(bad)
    return out


def test_holistic_finds_the_astronaut_and_quantities_are_plausible():
    rgb = letterbox(skimage.data.astronaut())
    intr = Intrinsics.from_fov(640, 480)
    with HolisticTracker(still=True) as tracker:
        kp = tracker.process(rgb)
        nobody = tracker.process(letterbox(skimage.data.coffee()))
        camera_man = tracker.process(np.ascontiguousarray(np.repeat(skimage.data.camera()[:, :, None], 3, axis=2)))
    assert kp.person and camera_man.person and not nobody.person
    for name in ("nose", "left_shoulder", "right_shoulder", "left_hip", "right_hip"):
        assert kp.pose_vis[POSE[name]] > 0.9, name
    # the subject's left appears on the image's right (un-mirrored camera)
    assert kp.pose_uv[POSE["left_shoulder"], 0] > kp.pose_uv[POSE["right_shoulder"], 0]
    lift(kp, np.full((480, 640), PLANE_M, np.float32), intr)
    ls, rs = kp.point("left_shoulder"), kp.point("right_shoulder")
    assert ls is not None and rs is not None
    width = float(np.linalg.norm(ls - rs))
    assert 0.2 < width < 0.8, width  # a person's shoulders at 1.5 m
    assert (R_OP_CAM @ ls)[1] > (R_OP_CAM @ rs)[1]  # operator frame: left is +y
    b = body_state(kp)
    assert b.hips_valid
    assert b.hip_center_cam[2] == pytest.approx(PLANE_M, abs=0.01)
    assert np.all(np.isfinite(b.hip_center)) and abs(b.hip_yaw) < 0.7
    # the hips lie below the shoulders (camera y points down)
    assert b.hip_center_cam[1] > (ls[1] + rs[1]) / 2 + 0.1
    # no person: the mapper holds (zero base, arms released)
    m = BodyMapper("cam")
    out = m.step(body_state(nobody), nobody, 0.0, time.monotonic())
    assert all(np.allclose(s.twist, 0) for s in out if hasattr(s, "twist"))
    assert not any(getattr(s, "engaged", False) for s in out)
    # no depth: nothing 3-D, so nothing would be engaged
    kp2 = lift(kp, None, intr)
    assert not body_state(kp2).hips_valid


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([TELEMOMA, "vision", *args], capture_output=True, text=True, timeout=120)


def test_cli_json_for_a_photo_with_depth(photos):
    for extra in (["--depth-m", str(PLANE_M)], ["--depth", photos["depth"]]):
        r = _cli(photos["astronaut"], *extra, "--json")
        assert r.returncode == 0, r.stderr[-2000:]
        doc = json.loads(r.stdout)
        assert doc["person"] is True
        for name in ("left_hip", "right_hip", "left_shoulder", "right_shoulder", "left_ankle", "right_ankle",
                     "left_wrist", "right_wrist"):
            lm = doc["landmarks"][name]
            assert 0 <= lm["visibility"] <= 1 and isinstance(lm["x"], float) and isinstance(lm["y"], float)
        assert doc["landmarks"]["left_hip"]["xyz_m"][2] == pytest.approx(PLANE_M, abs=0.01)
        body = doc["body"]
        assert body["hip_center_m"][2] == pytest.approx(PLANE_M, abs=0.01)
        assert isinstance(body["hip_yaw_rad"], float)
        assert "hip_ankle_m" in body
        for side in ("left", "right"):
            assert set(body["hands"][side]) >= {"palm_pose", "grip", "tracked"}
        assert doc["engaged"]["base"] is True


def test_cli_without_depth_no_person_and_errors(photos, tmp_path):
    r = _cli(photos["astronaut"], "--json", "--overlay", str(tmp_path / "o.png"))
    assert r.returncode == 0
    doc = json.loads(r.stdout)
    assert doc["person"] and "xyz_m" not in doc["landmarks"]["left_hip"] and doc["body"]["hip_center_m"] is None
    assert cv2.imread(str(tmp_path / "o.png")).shape == (480, 640, 3)
    r = _cli(photos["coffee"], "--json")
    assert r.returncode == 1 and json.loads(r.stdout)["person"] is False
    r = _cli(photos["coffee"])
    assert r.returncode == 1 and "no person" in r.stdout + r.stderr
    r = _cli(photos["broken"])
    assert r.returncode == 2 and "cannot read" in r.stderr
    r = _cli(photos["coffee"], "--depth", photos["depth"])  # 600x400 image, 640x480 depth
    assert r.returncode == 2 and "aligned" in r.stderr
    r = _cli()
    assert r.returncode == 2 and "IMAGE" in r.stderr
    r = _cli("--help")
    assert r.returncode == 0 and "--depth-m" in r.stdout and "--camera" in r.stdout


def test_cli_live_camera_errors_and_file_camera(photos):
    r = _cli("--camera", "realsense", "--duration", "1")
    assert r.returncode == 1 and "no RealSense camera found" in r.stderr
    r = _cli("--camera", f"file:{photos['astronaut']}", "--depth-m", "1.5", "--duration", "2")
    assert r.returncode == 0, r.stderr[-2000:]
    assert "frames" in r.stderr and "reference" in r.stderr


@pytest.mark.ros
def test_live_device_publishes_overlay_and_keypoints_and_retakes(ros_node, photos):
    import rospy
    from sensor_msgs.msg import Image
    from std_msgs.msg import Empty
    from visualization_msgs.msg import MarkerArray

    from telemoma.devices.vision.device import VisionDevice

    got = {"overlay": None, "raw": 0}
    subs = [rospy.Subscriber("/telemoma/vision/cam/overlay", Image, lambda m: got.__setitem__("overlay", m)),
            rospy.Subscriber("/telemoma/raw/vision/keypoints", MarkerArray,
                             lambda m: got.__setitem__("raw", got["raw"] + 1))]
    samples = []
    params = {"camera": f"file:{photos['astronaut']}", "camera_params": {"depth_m": 1.5, "fps": 15},
              "reference": {"countdown_s": 0.5}, "show": False}
    dev = VisionDevice("cam", ["left_arm", "right_arm", "base", "torso"], params, samples.append)
    dev.start()
    try:
        wait_for(lambda: got["overlay"] is not None and got["raw"] > 3, 30, what="overlay and keypoint topics")
        ov = got["overlay"]
        assert (ov.width, ov.height, ov.encoding) == (640, 480, "rgb8")
        wait_for(lambda: dev.mapper.capture.state == "ready", 20, what="the reference pose")
        retake = rospy.Publisher("/telemoma/raw/vision/retake_reference", Empty, queue_size=1)
        wait_for(lambda: retake.get_num_connections() > 0, 10, what="retake subscriber")
        retake.publish(Empty())
        wait_for(lambda: dev.mapper.capture.captures >= 2, 20, what="a re-taken reference")
    finally:
        dev.stop()
        for s in subs:
            s.unregister()
    assert dev.frames > 5
    # a still photo, no hands: the base is stopped and the arms never engage
    assert all(np.allclose(s.twist, 0) for s in samples if hasattr(s, "twist"))
    assert not any(getattr(s, "engaged", False) for s in samples)


@pytest.mark.ros
def test_ros_camera_source_reads_image_depth_and_info(ros_node):
    import rospy
    from sensor_msgs.msg import CameraInfo, Image

    from telemoma.devices.vision.camera import open_source

    ns = "/test_cam"
    pubs = {
        "c": rospy.Publisher(f"{ns}/color/image_raw", Image, queue_size=1, latch=True),
        "d": rospy.Publisher(f"{ns}/aligned_depth_to_color/image_raw", Image, queue_size=1, latch=True),
        "i": rospy.Publisher(f"{ns}/color/camera_info", CameraInfo, queue_size=1, latch=True),
    }
    stamp = rospy.Time.now()
    rgb = np.zeros((48, 64, 3), np.uint8)
    rgb[:, :, 0] = 200
    c = Image(height=48, width=64, encoding="rgb8", step=192, data=rgb.tobytes())
    d = Image(height=48, width=64, encoding="16UC1", step=128, data=np.full((48, 64), 1234, np.uint16).tobytes())
    c.header.stamp = d.header.stamp = stamp
    info = CameraInfo(width=64, height=48, K=[50.0, 0, 31.5, 0, 51.0, 23.5, 0, 0, 1])
    pubs["i"].publish(info)
    pubs["d"].publish(d)
    src = open_source(f"ros:{ns}", {"connect_timeout": 10})
    deadline = time.monotonic() + 10
    frame = None

    def publish_color() -> None:
        c.header.stamp = d.header.stamp = rospy.Time.now()
        pubs["d"].publish(d)
        time.sleep(0.05)
        pubs["c"].publish(c)

    import threading

    stop = threading.Event()
    th = threading.Thread(target=lambda: [publish_color() for _ in iter(lambda: stop.wait(0.1), True)], daemon=True)
    th.start()
    try:
        src.start()
        while time.monotonic() < deadline:
            frame = src.read(1.0)
            if frame is not None and frame.depth_m is not None and frame.intrinsics.fx == 50.0:
                break
    finally:
        stop.set()
        src.stop()
        for p in pubs.values():
            p.unregister()
    assert frame is not None and frame.depth_m is not None
    assert frame.rgb.shape == (48, 64, 3) and frame.rgb[0, 0, 0] == 200
    assert frame.depth_m[10, 10] == pytest.approx(1.234)
    assert (frame.intrinsics.fx, frame.intrinsics.fy, frame.intrinsics.cx) == (50.0, 51.0, 31.5)


def test_ros_camera_source_without_a_node_says_so(ros_master):
    code = "from telemoma.devices.vision.camera import open_source; open_source('ros:/camera').start()"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode != 0 and "no ROS node in this process to subscribe to /camera/color/image_raw" in r.stderr
    # and without a master, that is what it says
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:9")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, env=env)
    assert r.returncode != 0 and "no ROS master at ROS_MASTER_URI=http://127.0.0.1:9" in r.stderr


CAMERA_BAG = os.path.join(os.path.dirname(__file__), "data", "vision_camera.bag")


def test_bag_camera_source_decodes_compressed_colour_depth_and_info():
    from telemoma.devices.vision.camera import open_source

    src = open_source(f"bag:{CAMERA_BAG}", {"compressed": True, "rate": 5.0})
    src.start()
    frames = []
    with pytest.raises(EOFError):
        while True:
            f = src.read(1.0)
            if f is not None:
                frames.append(f)
    src.stop()
    assert len(frames) == 6
    f = frames[-1]
    assert f.rgb.shape == (480, 640, 3) and f.depth_m is not None
    assert float(np.median(f.depth_m)) == pytest.approx(1.5)
    assert f.intrinsics.fx == pytest.approx(Intrinsics.from_fov(640, 480).fx)
    with pytest.raises(Exception, match="no messages on /other/color/image_raw"):
        open_source(f"bag:{CAMERA_BAG}", {"namespace": "/other"}).start()


def test_device_tracks_the_operator_from_a_recorded_camera_bag():
    from telemoma.devices.vision.device import VisionDevice

    samples = []
    params = {"camera": f"bag:{CAMERA_BAG}", "camera_params": {"compressed": True}, "show": False}
    dev = VisionDevice("cam", ["base", "left_arm", "right_arm"], params, samples.append)
    dev.start()
    wait_for(lambda: dev._thread is not None and not dev._thread.is_alive(), 60, what="the end of the camera bag")
    dev.stop()
    assert dev.frames == 6
    kp = dev.last_keypoints
    assert kp is not None and kp.person
    b = body_state(kp)
    assert b.hips_valid and b.hip_center_cam[2] == pytest.approx(1.5, abs=0.01)
    assert dev.overlay is not None and dev.overlay.shape == (480, 640, 3)
    # end of stream: an explicit stop, then silence (the channel's staleness holds the robot)
    assert np.allclose(samples[-3].twist, 0) and not samples[-1].engaged


def test_unbundled_model_is_a_clear_error_not_a_download(photos):
    # only the "full" pose model ships in the wheel; 0 and 2 would make MediaPipe fetch from the internet
    r = _cli(photos["astronaut"], "--depth-m", "1.5", "--model-complexity", "0", "--json")
    assert r.returncode == 2
    assert "model_complexity 0 needs" in r.stderr and "pose_landmark_lite.tflite" in r.stderr
    assert "Traceback" not in r.stderr and "urlopen" not in r.stderr
