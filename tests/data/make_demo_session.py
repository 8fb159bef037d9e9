"""Write the bundled demo recording tests/data/demo_session.bag with `rosbags`.

A synthetic 26 s two-handed whole-body VR session in the VR raw stream format (topics under
/telemoma/raw/vr/: left|right/pose PoseStamped in OpenVR's standing space (+y up, -z forward,
+x right), left|right/joy Joy with axes [trigger, grip, stick_x, stick_y] and buttons
[grip, trigger, menu, stick, a/x, b/y], hmd/pose). Controllers at 50 Hz, the headset at 10 Hz.

The operator (all motion in minimum-jerk segments plus a little seeded hand tremor):
  0.0- 1.0  stands still, hands at rest;
  1.0- 8.0  right grip held: the right hand reaches 12 cm forward and 6 cm up while turning the
            wrist 0.3 rad, then draws a 4 cm circle; the right trigger closes the gripper (4-5 s)
            and opens it again (6.5-7.5 s);
  2.5- 9.0  left grip held: the left hand moves 8 cm forward, 5 cm left and 4 cm up and back;
  9.0-10.0  both grips released, hands drift back to rest (must be ignored);
 10.0-14.0  left stick: forward (vx), then right (lateral), back to centre;
 12.0-16.0  right stick: up (torso rises), a turn (yaw), then down (torso lowers);
 16.0-24.0  whole body: both grips held, hands move 6 cm forward while the left stick drives the
            base slowly forward and the right stick lifts the torso; both triggers half closed;
 24.0-26.0  everything released.

Run: .venv/bin/python tests/data/make_demo_session.py  (writes tests/data/demo_session.bag)
"""

import math
import os
import random
from typing import Dict, List, Tuple

import numpy as np
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "demo_session.bag")
RATE = 50.0
HMD_EVERY = 5  # headset at 10 Hz
DURATION = 26.0
T0 = 2000.0
PREFIX = "/telemoma/raw/vr"
REST = {"left": np.array([-0.22, 1.0, -0.30]), "right": np.array([0.22, 1.0, -0.30])}

ts = get_typestore(Stores.ROS1_NOETIC)
T = ts.types


def minjerk(t: float, t0: float, t1: float) -> float:
    """0 -> 1 minimum-jerk blend between t0 and t1."""
    u = min(1.0, max(0.0, (t - t0) / (t1 - t0)))
    return u * u * u * (10 - 15 * u + 6 * u * u)


def bump(t: float, t0: float, t1: float) -> float:
    """0 -> 1 -> 0 over [t0, t1] (up in the first half, down in the second)."""
    mid = (t0 + t1) / 2
    return minjerk(t, t0, mid) - minjerk(t, mid, t1)


def vr(forward: float = 0.0, left: float = 0.0, up: float = 0.0) -> np.ndarray:
    """A displacement given in the operator's terms, in VR coordinates (forward = -z, left = -x)."""
    return np.array([-left, up, -forward])


def quat_vr(yaw_up: float = 0.0, pitch: float = 0.0) -> Tuple[float, float, float, float]:
    """Rotation about VR +y (turning the wrist left) then about VR +x (tilting)."""
    cy, sy = math.cos(yaw_up / 2), math.sin(yaw_up / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    # q = q_yaw * q_pitch
    return (cy * sp, sy * cp, -sy * sp, cy * cp)


class Tremor:
    """Smoothed random hand tremor (sub-millimetre), deterministic."""

    def __init__(self, seed: int) -> None:
        self.rng = random.Random(seed)
        self.v = np.zeros(3)

    def __call__(self) -> np.ndarray:
        self.v = 0.9 * self.v + 0.1 * np.array([self.rng.gauss(0, 0.0006) for _ in range(3)])
        return self.v


def right_hand(t: float) -> Tuple[np.ndarray, Tuple[float, float, float, float], float, float]:
    """Position offset, orientation, grip (0..1), trigger (0..1)."""
    reach = minjerk(t, 1.3, 3.5)
    circle = minjerk(t, 3.5, 6.5)
    a = 2 * math.pi * circle
    p = vr(forward=0.12 * reach, up=0.06 * reach) + vr(left=0.04 * math.sin(a), up=0.04 * (1 - math.cos(a)) / 2)
    p = p - vr(forward=0.12, up=0.06) * minjerk(t, 6.8, 8.0)  # back toward the start, still gripped
    p = p + vr(forward=0.06) * minjerk(t, 16.5, 20.0) - vr(forward=0.06) * minjerk(t, 21.0, 23.5)
    p = p + vr(forward=0.05) * minjerk(t, 8.1, 9.5)  # released: must not move the robot
    yaw = 0.3 * (minjerk(t, 1.3, 3.5) - minjerk(t, 6.8, 8.0))
    grip = 1.0 if (1.0 <= t < 8.05 or 16.0 <= t < 24.0) else 0.0
    trigger = minjerk(t, 4.0, 5.0) - minjerk(t, 6.5, 7.5) + 0.5 * (minjerk(t, 18.0, 19.0) - minjerk(t, 22.5, 23.5))
    return p, quat_vr(yaw), grip, trigger


def left_hand(t: float) -> Tuple[np.ndarray, Tuple[float, float, float, float], float, float]:
    s = bump(t, 2.8, 8.8)
    p = vr(forward=0.08 * s, left=0.05 * s, up=0.04 * s)
    p = p - vr(left=0.04) * minjerk(t, 9.0, 9.8)  # released
    p = p + vr(forward=0.06) * minjerk(t, 16.5, 20.0) - vr(forward=0.06) * minjerk(t, 21.0, 23.5)
    pitch = 0.2 * s
    grip = 1.0 if (2.5 <= t < 9.0 or 16.0 <= t < 24.0) else 0.0
    trigger = 0.5 * (minjerk(t, 18.0, 19.0) - minjerk(t, 22.5, 23.5))
    return p, quat_vr(0.0, pitch), grip, trigger


def sticks(t: float) -> Dict[str, Tuple[float, float]]:
    """(stick_x, stick_y) per hand: right +, forward/up +."""
    lx = 0.7 * bump(t, 12.0, 14.0)
    ly = 0.8 * bump(t, 10.0, 12.2) + 0.3 * bump(t, 17.0, 22.0)
    rx = -0.6 * bump(t, 13.5, 15.0)
    ry = 0.9 * bump(t, 12.0, 13.5) - 0.9 * bump(t, 15.0, 16.0) + 0.6 * bump(t, 19.0, 21.0)
    return {"left": (lx, ly), "right": (rx, ry)}


def header(t: float, frame: str):
    sec = int(t)
    return T["std_msgs/msg/Header"](seq=0, stamp=T["builtin_interfaces/msg/Time"](
        sec=sec, nanosec=int(round((t - sec) * 1e9))), frame_id=frame)


def pose_msg(t: float, pos: np.ndarray, q: Tuple[float, float, float, float]):
    return T["geometry_msgs/msg/PoseStamped"](header=header(t, "vr_world"), pose=T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=float(pos[0]), y=float(pos[1]), z=float(pos[2])),
        orientation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3])))


def joy_msg(t: float, axes: List[float], buttons: List[int]):
    return T["sensor_msgs/msg/Joy"](header=header(t, ""), axes=np.array(axes, dtype=np.float32),
                                    buttons=np.array(buttons, dtype=np.int32))


def main() -> str:
    if os.path.exists(OUT):
        os.remove(OUT)
    pose_t, joy_t = "geometry_msgs/msg/PoseStamped", "sensor_msgs/msg/Joy"
    tremor = {"left": Tremor(1), "right": Tremor(2)}
    writer = Writer(OUT)
    writer.set_compression(Writer.CompressionFormat.BZ2)  # ~5x smaller; Debian's rosbag reads bz2
    with writer as w:
        conns = {topic: w.add_connection(f"{PREFIX}/{topic}", typ, typestore=ts)
                 for topic, typ in (("left/pose", pose_t), ("right/pose", pose_t), ("left/joy", joy_t),
                                    ("right/joy", joy_t), ("hmd/pose", pose_t))}
        for k in range(int(round(DURATION * RATE))):
            t = k / RATE
            stamp = T0 + t
            ns = int(round(stamp * 1e9))
            st = sticks(t)
            for side, fn in (("left", left_hand), ("right", right_hand)):
                off, q, grip, trigger = fn(t)
                pos = REST[side] + off + tremor[side]()
                trigger = float(min(1.0, max(0.0, trigger)))
                sx, sy = st[side]
                axes = [trigger, grip, float(sx), float(sy)]
                buttons = [int(grip > 0.5), int(trigger > 0.9), 0, 0, 0, 0]
                w.write(conns[f"{side}/joy"], ns, ts.serialize_ros1(joy_msg(stamp, axes, buttons), joy_t))
                w.write(conns[f"{side}/pose"], ns + 1000, ts.serialize_ros1(pose_msg(stamp, pos, q), pose_t))
            if k % HMD_EVERY == 0:
                w.write(conns["hmd/pose"], ns + 2000,
                        ts.serialize_ros1(pose_msg(stamp, np.array([0.0, 1.6, 0.0]), (0.0, 0.0, 0.0, 1.0)), pose_t))
    return OUT


if __name__ == "__main__":
    path = main()
    print(f"wrote {path} ({os.path.getsize(path) / 1e3:.0f} kB)")
