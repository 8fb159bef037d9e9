"""Depth over the remote link: 16-bit millimetres as lossless PNG, resized by nearest sample, on the
colour frames' drop-not-queue path; ROS depth messages converted; the console false-colours it."""

import struct

import numpy as np
import pytest

from conftest import Processes, wait_for
from remote_rig import RobotSide
from telemoma.remote import depth
from telemoma.remote.video import Adapter, CameraHub, VideoRequest


def test_png16_is_lossless_and_resizes_by_nearest_sample():
    rng = np.random.default_rng(3)
    d = rng.integers(0, 65536, size=(48, 64), dtype=np.uint16)
    assert np.array_equal(depth.decode_png16(depth.encode_png16(d, 64, 48)), d)
    small = depth.decode_png16(depth.encode_png16(d, 32, 24))
    assert small.shape == (24, 32) and set(np.unique(small)) <= set(np.unique(d))  # no value invented
    assert depth.decode_png16(b"not a png") is None
    import cv2

    assert depth.decode_png16(cv2.imencode(".png", np.zeros((4, 4), np.uint8))[1].tobytes()) is None  # 8-bit


def test_metres_become_millimetres_and_bad_readings_zero():
    m = np.array([[0.5, np.nan, np.inf], [-1.0, 70.0, 1.2341]], np.float32)
    assert depth.to_mm(m).tolist() == [[500, 0, 0], [0, 0, 1234]]
    with pytest.raises(ValueError, match="2-D"):
        depth.to_mm(np.zeros((2, 2, 3), np.uint16))
    with pytest.raises(ValueError, match="uint16 mm or float"):
        depth.to_mm(np.zeros((2, 2), np.int32))
    hub = CameraHub()
    with pytest.raises(ValueError, match="uint16"):
        hub.put_depth("d", np.zeros((2, 2), np.float32), 0.0)
    assert hub.latest("d") is None


def test_ros_depth_messages_are_read():
    from sensor_msgs.msg import CompressedImage, Image

    d = np.array([[1, 2, 3], [400, 500, 65535]], np.uint16)
    padded = np.zeros((2, 4), ">u2")  # big-endian rows with padding at the end
    padded[:, :3] = d
    msg = Image(height=2, width=3, encoding="16UC1", is_bigendian=1, step=8, data=padded.tobytes())
    assert depth.from_image_msg(msg).tolist() == d.tolist()
    f = np.array([[0.001, 0.002], [np.nan, 2.5]], "<f4")
    msg = Image(height=2, width=2, encoding="32FC1", is_bigendian=0, step=8, data=f.tobytes())
    assert depth.from_image_msg(msg).tolist() == [[1, 2], [0, 2500]]
    with pytest.raises(ValueError, match="unsupported depth encoding"):
        depth.from_image_msg(Image(height=1, width=1, encoding="rgb8", step=3, data=b"abc"))
    with pytest.raises(ValueError, match="short"):
        depth.from_image_msg(Image(height=2, width=3, encoding="16UC1", step=6, data=b"\0" * 6))
    png = depth.encode_png16(d, 3, 2)
    header = struct.pack("<iff", 0, 0.0, 0.0)  # compressed_depth_image_transport's ConfigHeader
    msg = CompressedImage(format="16UC1; compressedDepth png", data=header + png)
    assert depth.from_compressed_msg(msg).tolist() == d.tolist()
    with pytest.raises(ValueError, match="unsupported compressed depth"):
        depth.from_compressed_msg(CompressedImage(format="32FC1; compressedDepth", data=header + png))


def test_colouring_shows_no_reading_black_and_near_warmer_than_far():
    d = np.array([[0, 500, 4000]], np.uint16)
    rgb = depth.colorize(d, max_mm=4000)
    assert rgb.shape == (1, 3, 3) and rgb.dtype == np.uint8
    assert rgb[0, 0].tolist() == [0, 0, 0]
    assert rgb[0, 1, 0] > rgb[0, 1, 2] and rgb[0, 2, 2] > rgb[0, 2, 0]  # near red, far blue


def test_a_lossless_stream_backs_off_by_resolution_only():
    a = Adapter(VideoRequest("head_depth", width=640, height=480, quality=70))
    a.lossless = True
    for _ in range(3):
        a.on_drop()
    assert a.quality == 70 and a.size()[0] < 640


@pytest.fixture
def depth_side(tmp_path):
    procs = Processes()
    try:
        yield RobotSide(procs, str(tmp_path), dry_run=True, extra=["--synthetic-camera", "320x240@10", "--depth"])
    finally:
        procs.stop_all()


def test_depth_frames_cross_the_link_exactly(depth_side):
    link = depth_side.link("dora", video=[{"camera": "head_depth", "width": 160, "height": 120, "fps": 5}])
    try:
        assert link.cameras == ["head", "head_depth"]
        wait_for(lambda: "head_depth" in link.frames, 20, what="a depth frame")
        f = link.frames["head_depth"]
        assert f.header["enc"] == "png16" and f.header["unit"] == "mm" and (f.header["w"], f.header["h"]) == (160, 120)
        assert "head" not in link.frames  # only what was asked for
        mm = depth.decode_png16(f.jpeg)
        assert mm is not None and mm.shape == (120, 160)
        # the synthetic plane: 1000 + 4 * source row, a bar 500 mm nearer, a corner without readings
        assert (mm[: 120 // 8 - 1, : 160 // 8 - 1] == 0).all()
        rows = np.arange(120)[:, None]
        ok = (mm == 0) | (((mm.astype(int) - 1000) % 4 == 0) & (mm >= 500))
        assert ok.all()  # every reading is one the camera made: lossless, nothing blended
        plane = mm[60:, :].astype(int)
        far = plane.max(axis=1)
        assert ((far - 1000) // 4 == 2 * rows[60:, 0]).all()  # row r of 120 is source row 2r of 240
        assert 0.0 <= f.age_s < 2.0
    finally:
        link.stop()


def test_the_console_shows_depth_false_coloured(depth_side):
    from telemoma.channel.assignment import parse_assignment
    from telemoma.remote.console_sources import RemoteConsoleSource
    from telemoma.remote.operator_side import RemoteRobot
    from telemoma.remote.video import decode_jpeg
    from telemoma.robots import load_profile
    from telemoma.teleop import TeleopSession

    link = depth_side.link("ivy", video=[{"camera": "*", "width": 160, "height": 120, "fps": 5}])
    try:
        profile = load_profile(link.robot)
        script = "devices:\n  s:\n    type: scripted\n    parts: [base]\n"
        src = RemoteConsoleSource(TeleopSession(parse_assignment(script), profile, RemoteRobot(profile, link), 50.0),
                                  link)
        wait_for(lambda: {"head", "head_depth"} <= set(src.frames()), 20, what="colour and depth frames")
        _, data, header = src.frames()["head_depth"]
        assert header["enc"] == "png16" and data[:2] == b"\xff\xd8"  # shown as a JPEG picture
        rgb = decode_jpeg(data)
        assert rgb.shape == (120, 160, 3)
        assert rgb[:8, :8].max() < 40  # the corner without readings is black
        assert rgb[100:, 150:].max(axis=2).min() > 100  # a reading has a colour (far: blue)
        st = src.state()
        assert st["cameras"]["head_depth"]["enc"] == "png16" and st["cameras"]["head"]["enc"] == "jpeg"
    finally:
        link.stop()
