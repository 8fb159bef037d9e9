"""Write the SpaceMouse raw-stream regression bag (tests/data/spacemouse_session.bag) with `rosbags`.

Topics under /telemoma/raw/spacemouse/: `state` (sensor_msgs/Joy at 50 Hz: axes x, y, z, roll,
pitch, yaw in [-1, 1], buttons [mode, gripper]) and `status` (std_msgs/String). Session (s):

  0.0-0.5  at rest (left arm is the controlled part)
  0.5-1.0  x = 0.04: inside the dead zone (0.08)       -> no motion
  1.0-2.0  x = 0.54                                    -> left arm +x at 0.5 x arm_linear gain
  2.0-2.1  gripper button                              -> left gripper toggles (closes)
  2.5-2.6  mode button -> right arm; 2.6-3.0 y = 0.54  -> right arm +y
  3.0-3.1  mode button -> base; 3.1-3.6 x = 0.54, z = 0.9, yaw = 0.54 -> base (vx, wz); z unused
  3.6-3.7  mode button -> torso; 3.7-4.0 z = -0.54, x = 0.9 -> torso down; x unused
  4.0      status "disconnected": unplugged; 4.0-4.5 stray x = 0.9 readings (must be ignored)
  4.5      status "connected"; 4.5-5.0 at rest

Run: .venv/bin/python tests/data/make_spacemouse_bags.py
"""

import os
from typing import List, Optional, Tuple

from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

HERE = os.path.dirname(os.path.abspath(__file__))
T0 = 1000.0
RATE = 50.0
PREFIX = "/telemoma/raw/spacemouse"
Axes = Tuple[float, float, float, float, float, float]


def state_at(t: float) -> Tuple[Axes, List[int]]:
    z: Axes = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    b = [0, 0]
    if 0.5 <= t < 1.0:
        z = (0.04, 0.0, 0.0, 0.0, 0.0, 0.0)
    elif 1.0 <= t < 2.0:
        z = (0.54, 0.0, 0.0, 0.0, 0.0, 0.0)
    elif 2.0 <= t < 2.1:
        b = [0, 1]
    elif 2.5 <= t < 2.6 or 3.0 <= t < 3.1 or 3.6 <= t < 3.7:
        b = [1, 0]
    elif 2.6 <= t < 3.0:
        z = (0.0, 0.54, 0.0, 0.0, 0.0, 0.0)
    elif 3.1 <= t < 3.6:
        z = (0.54, 0.0, 0.9, 0.0, 0.0, 0.54)
    elif 3.7 <= t < 4.0:
        z = (0.9, 0.0, -0.54, 0.0, 0.0, 0.0)
    elif 4.0 <= t < 4.5:
        z = (0.9, 0.0, 0.0, 0.0, 0.0, 0.0)
    return z, b


def status_at(t: float) -> Optional[str]:
    if abs(t - 0.0) < 1e-9:
        return "connected SpaceMouseWireless at /dev/hidraw0"
    if abs(t - 4.0) < 1e-9:
        return "disconnected (unplugged? read error)"
    if abs(t - 4.5) < 1e-9:
        return "connected SpaceMouseWireless at /dev/hidraw0"
    return None


def write(path: str) -> None:
    ts = get_typestore(Stores.ROS1_NOETIC)
    T = ts.types
    Joy, Header, Time, String = (T["sensor_msgs/msg/Joy"], T["std_msgs/msg/Header"],
                                 T["builtin_interfaces/msg/Time"], T["std_msgs/msg/String"])
    import numpy as np

    if os.path.exists(path):
        os.remove(path)
    with Writer(path) as w:
        cs = w.add_connection(f"{PREFIX}/state", Joy.__msgtype__, typestore=ts)
        cst = w.add_connection(f"{PREFIX}/status", String.__msgtype__, typestore=ts)
        n = int(5.0 * RATE)
        for k in range(n + 1):
            t = round(k / RATE, 6)
            stamp = int((T0 + t) * 1e9)
            st = status_at(t)
            if st is not None:  # a status change comes before the reading of the same instant
                w.write(cst, stamp, ts.serialize_ros1(String(data=st), String.__msgtype__))
            axes, buttons = state_at(t)
            hdr = Header(seq=k, stamp=Time(sec=stamp // 10**9, nanosec=stamp % 10**9), frame_id="spacemouse")
            msg = Joy(header=hdr, axes=np.array(axes, dtype=np.float32), buttons=np.array(buttons, dtype=np.int32))
            w.write(cs, stamp + 1000, ts.serialize_ros1(msg, Joy.__msgtype__))


if __name__ == "__main__":
    write(os.path.join(HERE, "spacemouse_session.bag"))
    print("wrote spacemouse_session.bag")
