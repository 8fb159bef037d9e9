"""Write tests/data/vision_session.bag: a recorded vision keypoint stream with known answers.

A synthetic operator (telemoma.devices.vision.synthetic, exact geometry) performs, at 30 frames/s:
stand still (reference), raise the right hand 10 cm and push the left hand 5 cm forward, step
0.3 m towards the camera and back, crouch 10 cm, pinch with the left hand. The stream is written
in the vision device's raw layout (visualization_msgs/MarkerArray on /telemoma/raw/vision/keypoints,
see rawmsg.py) with the `rosbags` library; /telemoma/expected/vision (std_msgs/String) carries the
ground truth the replay must reproduce (JSON). Run: .venv/bin/python tests/data/make_vision_bag.py
"""

import json
import os
import sys

import numpy as np
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

from telemoma.devices.vision.landmarks import N_HAND
from telemoma.devices.vision.synthetic import HandPose, OperatorPose, Scene

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "vision_session.bag")
FPS = 30.0
T0 = 1_700_000_000.0  # bag start (wall-clock seconds)


def lerp(a: float, b: float, s: float) -> float:
    return a + (b - a) * min(1.0, max(0.0, s))


def pose_at(t: float) -> OperatorPose:
    lift = lerp(0.0, 0.10, (t - 1.0) / 0.8)  # right hand rises 10 cm over 1.0-1.8 s
    push = lerp(0.0, 0.05, (t - 1.0) / 0.8)  # left hand 5 cm forward
    fwd = 0.3 if 3.0 <= t < 4.5 else 0.0  # step towards the camera and back
    crouch = lerp(0.0, 0.10, (t - 5.5) / 0.5)  # crouch 10 cm over 5.5-6.0 s
    pinch = 0.02 if t >= 7.0 else 0.08  # left pinch at 7 s (ratio 0.22 < grip_close)
    return OperatorPose(forward=fwd, crouch=crouch, hands={
        "left": HandPose((0.3 + push, 0.2, 0.3), pinch_m=pinch),
        "right": HandPose((0.3, -0.2, 0.3 + lift)),
    })


DURATION = 8.0
EXPECTED = {
    "device_params": {"reference": {"countdown_s": 0.5}},
    "duration_s": DURATION,
    "arm_total_m": {"left": [0.05, 0.0, 0.0], "right": [0.0, 0.0, 0.10]},
    "base_vx_while_stepped": 0.2,  # base_gain 1 * (0.3 m - 0.1 m dead zone)
    "base_step_window_s": [3.0, 4.5],
    "torso_total_m": -0.07,  # 10 cm crouch - 3 cm dead zone, delta mode (no robot observation)
    "gripper_final": {"left": 0.0, "right": 1.0},
}


def main() -> int:
    ts = get_typestore(Stores.ROS1_NOETIC)
    Marker = ts.types["visualization_msgs/msg/Marker"]
    MarkerArray = ts.types["visualization_msgs/msg/MarkerArray"]
    Header = ts.types["std_msgs/msg/Header"]
    Time = ts.types["builtin_interfaces/msg/Time"]
    Duration = ts.types["builtin_interfaces/msg/Duration"]
    Point = ts.types["geometry_msgs/msg/Point"]
    Pose = ts.types["geometry_msgs/msg/Pose"]
    Quaternion = ts.types["geometry_msgs/msg/Quaternion"]
    Vector3 = ts.types["geometry_msgs/msg/Vector3"]
    ColorRGBA = ts.types["std_msgs/msg/ColorRGBA"]
    String = ts.types["std_msgs/msg/String"]
    scene = Scene()

    def marker(ns: str, mid: int, stamp: object, pts: np.ndarray, vis: np.ndarray) -> object:
        return Marker(
            header=Header(seq=0, stamp=stamp, frame_id="camera_color_optical_frame"), ns=ns, id=mid, type=8, action=0,
            pose=Pose(position=Point(x=0.0, y=0.0, z=0.0), orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)),
            scale=Vector3(x=0.02, y=0.02, z=0.0), color=ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0),
            lifetime=Duration(sec=0, nanosec=0), frame_locked=False,
            points=[Point(x=float(x), y=float(y), z=float(z)) for x, y, z in pts],
            colors=[ColorRGBA(r=1.0, g=1.0, b=1.0, a=float(a)) for a in vis],
            text="", mesh_resource="", mesh_use_embedded_materials=False)

    if os.path.exists(OUT):
        os.remove(OUT)
    w = Writer(OUT)
    w.set_compression(Writer.CompressionFormat.BZ2)  # keeps the test data small
    with w:
        kp_conn = w.add_connection("/telemoma/raw/vision/keypoints", MarkerArray.__msgtype__, typestore=ts)
        ex_conn = w.add_connection("/telemoma/expected/vision", String.__msgtype__, typestore=ts)
        w.write(ex_conn, int(T0 * 1e9), ts.serialize_ros1(String(data=json.dumps(EXPECTED)), String.__msgtype__))
        for i in range(int(DURATION * FPS)):
            t = i / FPS
            kp = scene.keypoints(pose_at(t))
            ns = int(round((T0 + t) * 1e9))
            stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
            markers = [marker("pose", 0, stamp, kp.pose_xyz, kp.pose_vis)]
            for j, side in enumerate(("left", "right")):
                h = kp.hands.get(side)
                if h is not None and h.xyz is not None:
                    markers.append(marker(f"{side}_hand", j + 1, stamp, h.xyz, np.ones(N_HAND)))
            w.write(kp_conn, ns, ts.serialize_ros1(MarkerArray(markers=markers), MarkerArray.__msgtype__))
    print(f"wrote {OUT} ({int(DURATION * FPS)} frames)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
