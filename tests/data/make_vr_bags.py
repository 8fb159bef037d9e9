"""Write the VR raw-stream regression bags (tests/data/vr_*.bag) with `rosbags`.

Each bag is a scripted operator session in the VR raw stream format (topics under /telemoma/raw/vr/:
left|right/pose PoseStamped, left|right/joy Joy, hmd/pose PoseStamped), 50 Hz, with known motion so the
tests can check what the parser must produce:

- vr_reanchor.bag: the right hand moves without the grip (ignored), with it (followed), is released and
  moved far away (ignored), gripped again elsewhere (re-anchored: no jump) and moved; three trigger
  clicks while moving. Expected right-arm motion: +0.10 m x, +0.05 m z, +0.2 rad about z.
- vr_lost_tracking.bag: the left grip is held throughout; the controller loses tracking (NaN position)
  for 0.3 s and comes back 0.2 m away. Expected left-arm motion: +0.06 m y, no jump.
- vr_phone_session.bag: a phone's raw stream (/telemoma/raw/phone/pose + joy, buttons = [engage, gripper,
  align]): moved without engage (ignored), engaged and moved forward 0.05 m, a gripper press, released and
  moved, engaged again elsewhere and moved up 0.02 m, 0.1 s of lost tracking, then 0.01 m more up.
  Expected arm motion: +0.05 m x, +0.03 m z; gripper closed once.
- vr_sticks_menu.bag: left stick forward/right, right stick yaw/up, a stick inside the dead zone, then
  the menu button while the headset faces VR +x, then the right hand moves along VR +x (now forward).
  Expected right-arm motion after the alignment: +0.10 m x.

Run: .venv/bin/python tests/data/make_vr_bags.py
"""

import math
import os
from typing import Callable, Dict, List, Optional, Tuple

from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

HERE = os.path.dirname(os.path.abspath(__file__))
RATE = 50.0
T0 = 1000.0  # bag time of the first frame
PREFIX = "/telemoma/raw/vr"

ts = get_typestore(Stores.ROS1_NOETIC)
T = ts.types
Vec = Tuple[float, float, float]
Quat = Tuple[float, float, float, float]
# One controller's reading: position, quaternion, axes [trigger, grip, sx, sy], buttons (6)
Reading = Tuple[Vec, Quat, List[float], List[int]]
Frame = Dict[str, Optional[Reading]]  # "left"/"right"/"hmd" -> reading (hmd: axes/buttons unused)
IDENTITY: Quat = (0.0, 0.0, 0.0, 1.0)


def yaw_quat(yaw: float) -> Quat:
    """Rotation about VR +y (up)."""
    return (0.0, math.sin(yaw / 2), 0.0, math.cos(yaw / 2))


def lerp(a: float, b: float, u: float) -> float:
    return a + (b - a) * min(1.0, max(0.0, u))


def buttons(grip: bool = False, trigger: bool = False, menu: bool = False) -> List[int]:
    return [int(grip), int(trigger), int(menu), 0, 0, 0]


def header(t: float, frame: str = "vr_world"):
    sec = int(t)
    return T["std_msgs/msg/Header"](seq=0, stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=int(
        round((t - sec) * 1e9))), frame_id=frame)


def write_bag(name: str, duration: float, frame_at: Callable[[float], Frame]) -> str:
    import numpy as np

    path = os.path.join(HERE, name)
    if os.path.exists(path):
        os.remove(path)
    pose_t, joy_t = T["geometry_msgs/msg/PoseStamped"], T["sensor_msgs/msg/Joy"]
    with Writer(path) as w:
        conns = {}
        for topic, typ in (("left/pose", pose_t), ("right/pose", pose_t), ("left/joy", joy_t),
                           ("right/joy", joy_t), ("hmd/pose", pose_t)):
            conns[topic] = w.add_connection(f"{PREFIX}/{topic}", typ.__msgtype__, typestore=ts)
        n = int(round(duration * RATE))
        for k in range(n):
            t = k / RATE
            stamp = T0 + t
            ns = int(round(stamp * 1e9))
            for key, reading in frame_at(t).items():
                if reading is None:
                    continue
                pos, q, axes, btns = reading
                pose = pose_t(header=header(stamp), pose=T["geometry_msgs/msg/Pose"](
                    position=T["geometry_msgs/msg/Point"](x=pos[0], y=pos[1], z=pos[2]),
                    orientation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3])))
                topic = "hmd/pose" if key == "hmd" else f"{key}/pose"
                if key != "hmd":
                    joy = joy_t(header=header(stamp, ""), axes=np.array(axes, dtype=np.float32),
                                buttons=np.array(btns, dtype=np.int32))
                    w.write(conns[f"{key}/joy"], ns, ts.serialize_ros1(joy, joy_t.__msgtype__))
                w.write(conns[topic], ns + 1000, ts.serialize_ros1(pose, pose_t.__msgtype__))
    return path


def reanchor(t: float) -> Frame:
    x, y, z, yaw = 0.2, 1.0, -0.3, 0.0
    grip = False
    if t < 0.4:  # no grip: moving must not move the arm
        x += lerp(0, 0.05, t / 0.4)
    else:
        x += 0.05
    if 0.4 <= t < 1.4:  # grip: forward 0.10 m (-z) and 0.2 rad about up
        grip = True
    z -= lerp(0, 0.10, (t - 0.44) / 0.9)  # starts after the engaging frame, ends before the release
    yaw = lerp(0, 0.2, (t - 0.44) / 0.9)
    # released: hand goes 0.3 m back (+z); then gripped again there and moved 0.05 m up
    z += lerp(0, 0.3, (t - 1.4) / 0.4)
    if t >= 1.8:
        grip = True
    y += lerp(0, 0.05, (t - 1.9) / 0.8)
    clicks = [(2.0, 2.1), (2.3, 2.4), (2.6, 2.7)]
    trigger = 1.0 if any(a <= t < b for a, b in clicks) else 0.0
    return {
        "right": ((x, y, z), yaw_quat(yaw), [trigger, float(grip), 0.0, 0.0], buttons(grip, trigger > 0.9)),
        "left": ((-0.2, 1.0, -0.3), IDENTITY, [0.0, 0.0, 0.0, 0.0], buttons()),
        "hmd": ((0.0, 1.6, 0.0), IDENTITY, [], []),
    }


def lost_tracking(t: float) -> Frame:
    x = -0.1
    nan = float("nan")
    x -= lerp(0, 0.03, t / 0.6)  # -x in VR = robot +y (left)
    reading: Reading
    if 0.6 <= t < 0.9:
        reading = ((nan, nan, nan), IDENTITY, [0.0, 1.0, 0.0, 0.0], buttons(grip=True))
    else:
        jump = 0.2 if t >= 0.9 else 0.0
        x -= lerp(0, 0.03, (t - 0.9) / 0.6)
        reading = ((x, 1.0 + jump, -0.3), IDENTITY, [0.0, 1.0, 0.0, 0.0], buttons(grip=True))
    return {"left": reading, "right": None}


def sticks_menu(t: float) -> Frame:
    lx = ly = rx = ry = 0.0
    if t < 0.5:
        ly, lx = 1.0, 0.5
    elif t < 1.0:
        rx, ry = -1.0, 1.0
    elif t < 1.2:
        lx = ly = 0.1  # inside the dead zone
    menu = 1.05 <= t < 1.15
    hmd_yaw = -math.pi / 2  # the headset faces VR +x
    x = 0.2 + lerp(0, 0.10, (t - 1.3) / 0.8)
    grip = t >= 1.25
    return {
        "left": ((-0.2, 1.0, -0.3), IDENTITY, [0.0, 0.0, lx, ly], buttons()),
        "right": ((x, 1.0, -0.3), IDENTITY, [0.0, float(grip), rx, ry], buttons(grip=grip, menu=menu)),
        "hmd": ((0.0, 1.6, 0.0), yaw_quat(hmd_yaw), [], []),
    }


def write_phone_bag(name: str, duration: float) -> str:
    import numpy as np

    path = os.path.join(HERE, name)
    if os.path.exists(path):
        os.remove(path)
    pose_t, joy_t = T["geometry_msgs/msg/PoseStamped"], T["sensor_msgs/msg/Joy"]
    nan = float("nan")
    with Writer(path) as w:
        cp = w.add_connection("/telemoma/raw/phone/pose", pose_t.__msgtype__, typestore=ts)
        cj = w.add_connection("/telemoma/raw/phone/joy", joy_t.__msgtype__, typestore=ts)
        for k in range(int(round(duration * RATE))):
            t = k / RATE
            ns = int(round((T0 + t) * 1e9))
            x, y, z = 0.0, 1.2, -0.2
            x += lerp(0, 0.04, t / 0.3)  # not engaged yet
            z -= lerp(0, 0.05, (t - 0.34) / 0.9)  # engaged 0.3-1.3: forward
            z += lerp(0, 0.2, (t - 1.3) / 0.2)  # released: moved back
            y += lerp(0, 0.02, (t - 1.54) / 0.4)  # engaged again from 1.5: up
            y += lerp(0, 0.01, (t - 2.14) / 0.2)  # after the lost frames: up again
            engage = 0.3 <= t < 1.3 or t >= 1.5
            gripper = 0.5 <= t < 0.56
            lost = 2.0 <= t < 2.1
            pos = (nan, nan, nan) if lost else (x, y + (0.3 if t >= 2.1 else 0.0), z)
            joy = joy_t(header=header(T0 + t, ""), axes=np.zeros(0, dtype=np.float32),
                        buttons=np.array([int(engage), int(gripper), 0], dtype=np.int32))
            w.write(cj, ns, ts.serialize_ros1(joy, joy_t.__msgtype__))
            pose = pose_t(header=header(T0 + t, "phone_world"), pose=T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=pos[0], y=pos[1], z=pos[2]),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)))
            w.write(cp, ns + 1000, ts.serialize_ros1(pose, pose_t.__msgtype__))
    return path


def main() -> None:
    print(write_phone_bag("vr_phone_session.bag", 2.5))
    for name, dur, fn in (("vr_reanchor.bag", 3.0, reanchor), ("vr_lost_tracking.bag", 1.6, lost_tracking),
                          ("vr_sticks_menu.bag", 2.3, sticks_menu)):
        print(write_bag(name, dur, fn))


if __name__ == "__main__":
    main()
