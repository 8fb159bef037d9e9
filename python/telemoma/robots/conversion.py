"""Message conversion (numpy <-> ROS) and planar pose geometry for the robot interfaces."""

import math
import struct
from typing import Optional, Sequence, Tuple

import numpy as np

from ..frames import yaw_from_quat


def trajectory_msg(joint_names: Sequence[str]):
    """A one-point JointTrajectory for `joint_names` (header stamp 0 = "start now" for ros_controllers)."""
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    msg = JointTrajectory()
    msg.joint_names = list(joint_names)
    msg.points = [JointTrajectoryPoint()]
    return msg


def set_point(msg, positions: np.ndarray, horizon_s: Optional[float] = None) -> None:
    """Positions of the one-point trajectory (and its time_from_start, when given)."""
    pt = msg.points[0]
    pt.positions = positions.tolist()
    if horizon_s is not None:
        import genpy

        pt.time_from_start = genpy.Duration.from_sec(horizon_s)


class TrajectoryCodec:
    """The wire bytes of a one-point JointTrajectory with fixed joints and horizon, made without
    building a message: a precomputed prefix (header with seq 0, stamp 0, joint names, one point),
    the positions, a precomputed suffix (no velocities/accelerations/efforts, time_from_start).
    Byte-identical to genpy's serialisation of the same message (tests/test_robot_io.py)."""

    def __init__(self, joint_names: Sequence[str], horizon_s: float) -> None:
        from io import BytesIO

        msg = trajectory_msg(joint_names)
        set_point(msg, np.zeros(0), horizon_s)
        buf = BytesIO()
        msg.serialize(buf)
        whole = buf.getvalue()
        tail = 4 * 4 + 8  # positions (empty) + 3 empty arrays + duration
        self.prefix = whole[:len(whole) - tail]  # ends before the positions' length
        self.suffix = whole[len(whole) - tail + 4:]  # after the (empty) positions
        self.n = len(joint_names)
        self._count = struct.pack("<I", self.n)
        self._head = self.prefix + self._count  # everything before the positions

    def encode(self, positions: np.ndarray) -> bytearray:
        """Serialised message (seq 0 at offset 0: the publisher sets it) with these positions."""
        if positions.shape != (self.n,):
            raise ValueError(f"expected {self.n} positions, got shape {positions.shape}")
        out = bytearray(self._head)
        # tobytes() of a 1-D array is its values in order, contiguous or not; only the dtype can differ
        out += positions.tobytes() if positions.dtype is _F8 else np.ascontiguousarray(positions, dtype="<f8").tobytes()
        out += self.suffix
        return out


_F8 = np.dtype("<f8")


def twist_to(msg, v: np.ndarray) -> None:
    """Write (vx, vy, wz) into a geometry_msgs/Twist."""
    msg.linear.x, msg.linear.y, msg.linear.z = float(v[0]), float(v[1]), 0.0
    msg.angular.x, msg.angular.y, msg.angular.z = 0.0, 0.0, float(v[2])


def twist6_to(msg, v: np.ndarray) -> None:
    """Write a full (vx, vy, vz, wx, wy, wz) into a geometry_msgs/Twist."""
    msg.linear.x, msg.linear.y, msg.linear.z = (float(x) for x in v[:3])
    msg.angular.x, msg.angular.y, msg.angular.z = (float(x) for x in v[3:])


def odometry_to_arrays(msg) -> Tuple[np.ndarray, np.ndarray]:
    """nav_msgs/Odometry -> (x, y, yaw) in the odom frame, (vx, vy, wz) in the child (base) frame."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    t = msg.twist.twist
    pose = np.array([p.x, p.y, yaw_from_quat((q.x, q.y, q.z, q.w))])
    vel = np.array([t.linear.x, t.linear.y, t.angular.z])
    return pose, vel


def relative_pose(origin: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """(x, y, yaw) of `pose` in the frame of `origin` (both (x, y, yaw) in the same odom frame)."""
    (ox, oy, oyaw), (x, y, yaw) = _floats3(origin), _floats3(pose)  # floats: numpy scalars are slower
    c, s = math.cos(oyaw), math.sin(oyaw)
    dx, dy = x - ox, y - oy
    dyaw = (yaw - oyaw + math.pi) % (2 * math.pi) - math.pi
    return np.array([c * dx + s * dy, -s * dx + c * dy, dyaw])


def _floats3(v: Sequence[float]) -> Tuple[float, float, float]:
    x, y, z = v.tolist() if isinstance(v, np.ndarray) else v
    return float(x), float(y), float(z)
