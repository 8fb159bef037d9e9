"""Joint trajectories as a ros_controllers JointTrajectoryController executes them (ROS-free).

A received trajectory is checked (joint names, sizes, finite values, limits, increasing times), put into
the controller's joint order, and anchored at the controller's current desired state at its start time:
it replaces the running trajectory from that time on, as ros_controllers does. Between points the
desired state is a cubic Hermite spline when the points carry velocities, else linear.
"""

import math
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np

from telemoma.errors import TelemomaError

# FollowJointTrajectoryResult error codes (control_msgs).
SUCCESSFUL = 0
INVALID_GOAL = -1
INVALID_JOINTS = -2
OLD_HEADER_TIMESTAMP = -3
PATH_TOLERANCE_VIOLATED = -4
GOAL_TOLERANCE_VIOLATED = -5

LIMIT_MARGIN = 1e-3  # commands this close outside a limit are clamped, not rejected (IK round-off)
# A trajectory whose last point lies further in the past than this is stale and refused; closer than
# this (transport latency of a stamped single-point command) it is executed from now.
STALE_AFTER = 0.05


class TrajectoryRejected(TelemomaError, ValueError):
    def __init__(self, code: int, message: str) -> None:
        super().__init__(message)
        self.code = code


@dataclass(frozen=True)
class RawPoint:
    """One trajectory point as received, in the message's joint order."""

    positions: Sequence[float]
    velocities: Sequence[float]
    time_from_start: float


@dataclass(frozen=True)
class JointLimits:
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray


def reorder(joints: Sequence[str], msg_joints: Sequence[str]) -> List[int]:
    """Index into the message's joints for each controller joint; raises INVALID_JOINTS."""
    if len(set(msg_joints)) != len(msg_joints):
        raise TrajectoryRejected(INVALID_JOINTS, f"duplicate joint names in {list(msg_joints)}")
    unknown = [j for j in msg_joints if j not in joints]
    if unknown:
        raise TrajectoryRejected(INVALID_JOINTS, f"unknown joints {unknown}; this controller has {list(joints)}")
    missing = [j for j in joints if j not in msg_joints]
    if missing:
        raise TrajectoryRejected(INVALID_JOINTS, f"joints {missing} missing (partial goals are not allowed)")
    return [list(msg_joints).index(j) for j in joints]


def check_points(points: Sequence[RawPoint], order: Sequence[int], limits: JointLimits,
                 joint_names: Sequence[str]) -> Tuple[List[float], np.ndarray, Optional[np.ndarray]]:
    """Validated (times, positions[k, n], velocities[k, n] or None) in controller order; raises INVALID_GOAL."""
    n = len(order)
    times: List[float] = []
    pos = np.empty((len(points), n))
    vels = np.empty((len(points), n))
    have_vel = True
    for k, p in enumerate(points):
        if len(p.positions) != n:
            raise TrajectoryRejected(INVALID_GOAL, f"point {k}: {len(p.positions)} positions for {n} joints")
        if len(p.velocities) not in (0, n):
            raise TrajectoryRejected(INVALID_GOAL, f"point {k}: {len(p.velocities)} velocities for {n} joints")
        t = float(p.time_from_start)
        if not math.isfinite(t) or t < 0 or (times and t <= times[-1]):
            raise TrajectoryRejected(INVALID_GOAL, f"point {k}: time_from_start {t} must be >= 0 and increasing")
        q = np.asarray([p.positions[i] for i in order], dtype=np.float64)
        if not np.all(np.isfinite(q)):
            raise TrajectoryRejected(INVALID_GOAL, f"point {k}: non-finite position {q.tolist()}")
        bad = np.nonzero((q < limits.lower - LIMIT_MARGIN) | (q > limits.upper + LIMIT_MARGIN))[0]
        if bad.size:
            i = int(bad[0])
            raise TrajectoryRejected(
                INVALID_GOAL, f"point {k}: {joint_names[i]} = {q[i]:.4f} outside "
                              f"[{limits.lower[i]:.4f}, {limits.upper[i]:.4f}]")
        pos[k] = np.clip(q, limits.lower, limits.upper)
        if p.velocities:
            v = np.asarray([p.velocities[i] for i in order], dtype=np.float64)
            if not np.all(np.isfinite(v)):
                raise TrajectoryRejected(INVALID_GOAL, f"point {k}: non-finite velocity {v.tolist()}")
            vels[k] = v
        else:
            have_vel = False
        times.append(t)
    return times, pos, (vels if have_vel else None)


class Trajectory:
    """Desired joint state over absolute time (seconds, the controller's clock)."""

    def __init__(self, start: float, anchor_pos: np.ndarray, anchor_vel: np.ndarray, times: Sequence[float],
                 positions: np.ndarray, velocities: Optional[np.ndarray],
                 previous: Optional["Trajectory"] = None) -> None:
        self.start = start
        self.previous = previous  # followed until `start` (a trajectory stamped in the future)
        # knots: the anchor at `start`, then the points (points at or before the anchor time are dropped)
        keep = [k for k, t in enumerate(times) if start + t > start + 1e-9 or k == len(times) - 1]
        self.t = np.array([start] + [start + times[k] for k in keep if start + times[k] > start + 1e-9])
        pts = [positions[k] for k in keep if start + times[k] > start + 1e-9]
        if len(pts) == 0:  # a single point at time 0: jump target (the actual state is velocity limited)
            self.t = np.array([start, start + 1e-6])
            pts = [positions[-1]]
        self.q = np.vstack([anchor_pos] + pts)
        self.v: Optional[np.ndarray] = None
        if velocities is not None:
            vs = [velocities[k] for k in keep if start + times[k] > start + 1e-9] or [velocities[-1]]
            self.v = np.vstack([anchor_vel] + vs)

    @property
    def end(self) -> float:
        return float(self.t[-1])

    @property
    def goal(self) -> np.ndarray:
        return self.q[-1]

    def sample(self, now: float) -> Tuple[np.ndarray, np.ndarray]:
        """(positions, velocities) desired at `now`."""
        if now < self.start and self.previous is not None:
            return self.previous.sample(now)
        if now <= self.t[0]:
            return self.q[0].copy(), np.zeros_like(self.q[0]) if self.v is None else self.v[0].copy()
        if now >= self.t[-1]:
            return self.q[-1].copy(), np.zeros_like(self.q[-1])
        k = int(np.searchsorted(self.t, now, side="right")) - 1
        t0, t1 = self.t[k], self.t[k + 1]
        h = t1 - t0
        s = (now - t0) / h
        q0, q1 = self.q[k], self.q[k + 1]
        if self.v is None:
            return q0 + (q1 - q0) * s, (q1 - q0) / h
        v0, v1 = self.v[k] * h, self.v[k + 1] * h  # Hermite basis on s in [0, 1]
        s2, s3 = s * s, s * s * s
        q = (2 * s3 - 3 * s2 + 1) * q0 + (s3 - 2 * s2 + s) * v0 + (-2 * s3 + 3 * s2) * q1 + (s3 - s2) * v1
        dq = ((6 * s2 - 6 * s) * q0 + (3 * s2 - 4 * s + 1) * v0 + (-6 * s2 + 6 * s) * q1 + (3 * s2 - 2 * s) * v1)
        return q, dq / h


def truncate(traj: Trajectory, keep: int) -> Trajectory:
    """`traj` up to (not including) its point `keep` (0 = the first point after the anchor): it ends
    at rest on the last point kept, or holds its anchor when nothing is kept."""
    if keep <= 0:
        return hold(traj.start, traj.q[0])
    times = [float(t - traj.start) for t in traj.t[1:keep + 1]]
    vel = None
    if traj.v is not None:
        vel = traj.v[1:keep + 1].copy()
        vel[-1] = 0.0  # stop there
    return Trajectory(traj.start, traj.q[0], traj.v[0] if traj.v is not None else np.zeros_like(traj.q[0]),
                      times, traj.q[1:keep + 1], vel, traj.previous)


def hold(now: float, pos: np.ndarray) -> Trajectory:
    """A trajectory that keeps `pos` (what a stopped or cancelled controller does)."""
    z = np.zeros_like(pos)
    return Trajectory(now, pos.copy(), z, [0.0], pos[None, :].copy(), None)


def build(joints: Sequence[str], limits: JointLimits, msg_joints: Sequence[str], points: Sequence[RawPoint],
          stamp: float, now: float, current: Optional[Trajectory], actual: np.ndarray) -> Trajectory:
    """A validated trajectory replacing `current` from its start time; raises TrajectoryRejected.

    stamp 0 means "start now". Points already in the past are dropped; if none is left the trajectory
    is rejected with OLD_HEADER_TIMESTAMP, as ros_controllers ignores such a command."""
    if not points:
        raise TrajectoryRejected(INVALID_GOAL, "trajectory has no points")
    order = reorder(joints, msg_joints)
    times, pos, vel = check_points(points, order, limits, joints)
    start = stamp if stamp > 0 else now
    if start + times[-1] < now - STALE_AFTER:
        raise TrajectoryRejected(OLD_HEADER_TIMESTAMP,
                                 f"trajectory ended {now - start - times[-1]:.3f} s ago (header stamp too old)")
    if start < now:  # keep what is still ahead, re-anchored now
        keep = [k for k, t in enumerate(times) if start + t > now] or [len(times) - 1]
        times = [max(start + times[k] - now, 0.0) for k in keep]
        pos, vel = pos[keep], (vel[keep] if vel is not None else None)
        start = now
    if current is not None:
        anchor_q, anchor_v = current.sample(start)
    else:
        anchor_q, anchor_v = actual.copy(), np.zeros_like(actual)
    previous = current if (current is not None and start > now) else None
    if previous is not None:
        previous.previous = None  # one level of look-back is all a future start needs
    return Trajectory(start, anchor_q, anchor_v, times, pos, vel, previous)


def tolerances(joints: Sequence[str], entries: Sequence[Tuple[str, float]], default: float) -> np.ndarray:
    """Per-joint position tolerances from JointTolerance (name, position): >0 sets it, 0 keeps the
    default, <0 removes the check; names not in `joints` raise INVALID_JOINTS."""
    tol = np.full(len(joints), default, dtype=np.float64)
    for name, value in entries:
        if name not in joints:
            raise TrajectoryRejected(INVALID_JOINTS, f"tolerance for unknown joint {name!r}")
        if not math.isfinite(value):
            raise TrajectoryRejected(INVALID_GOAL, f"tolerance for {name} is not finite")
        i = list(joints).index(name)
        if value > 0:
            tol[i] = value
        elif value < 0:
            tol[i] = math.inf
    return tol


def step_toward(actual: np.ndarray, desired: np.ndarray, max_vel: np.ndarray, dt: float) -> np.ndarray:
    """The actual joints one tick later: tracking `desired`, but never faster than the joint limits."""
    step = np.clip(desired - actual, -max_vel * dt, max_vel * dt)
    return actual + step
