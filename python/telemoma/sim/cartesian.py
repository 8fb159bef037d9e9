"""Fetch's Cartesian twist controller (robot_controllers/CartesianTwistController), simulated.

geometry_msgs/TwistStamped on the command topic: an empty frame_id stops it; "end_effector_frame" means
the twist is in the tip frame; any other frame_id is taken as the chain root frame (no tf lookup, as
upstream). It stops when no command arrived for `timeout` s. Joint rates come from a damped
least-squares inverse of the chain Jacobian (telemoma.kinematics), scaled to the joint velocity limits;
while it runs it owns the arm joints (a trajectory on them stops it, and it stops the trajectory).
"""

import math
from typing import List, Optional

import numpy as np
import rospy
from geometry_msgs.msg import TwistStamped

from telemoma.frames import matrix_from_quat

from .config import CartesianTwistConfig
from .jtc import JointTrajectoryController
from .runtime import SimContext

DAMPING = 0.05


class CartesianTwistController:
    def __init__(self, cfg: CartesianTwistConfig, ctx: SimContext, urdf_xml: str,
                 controller: JointTrajectoryController) -> None:
        self.cfg = cfg
        self.ctx = ctx
        self.chain = None
        self.idx: Optional[np.ndarray] = None
        self.twist = np.zeros(6)
        self.stamp = -math.inf
        self.in_tip_frame = False
        self.active = False
        self.exposed: List[str] = []
        self.sub: Optional[rospy.Subscriber] = None
        try:
            from telemoma.kinematics import Chain

            self.chain = Chain(urdf_xml, cfg.root, cfg.tip)
            self.idx = ctx.store.indices(list(self.chain.joint_names))
        except (ImportError, ValueError) as exc:
            rospy.logwarn(f"sim: {cfg.topic} not simulated: kinematics unavailable ({exc})")

    def start(self) -> None:
        if self.chain is None:
            return
        self.sub = rospy.Subscriber(self.cfg.topic, TwistStamped, self._on_twist, queue_size=1, tcp_nodelay=True)
        self.exposed.append(f"sub {self.cfg.topic} geometry_msgs/TwistStamped ({self.cfg.root} -> {self.cfg.tip}, "
                            f"timeout {self.cfg.timeout} s)")

    def _on_twist(self, msg: TwistStamped) -> None:
        t = msg.twist
        v = np.array([t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z])
        if not np.all(np.isfinite(v)):
            rospy.logwarn_throttle(1.0, f"sim: ignored non-finite twist on {self.cfg.topic}")
            return
        with self.ctx.lock:
            if not msg.header.frame_id:  # upstream: an empty frame stops the controller
                self.active = False
                self.twist[:] = 0
                return
            self.twist, self.stamp = v, self.ctx.now()
            self.in_tip_frame = msg.header.frame_id == "end_effector_frame"
            if not self.active:
                self.active = True
                for other in self.ctx.store.claim(self, self.idx):
                    if hasattr(other, "displaced"):
                        other.displaced("cartesian_twist")

    def displaced(self, by: str) -> None:
        self.active = False

    def update(self, now: float, dt: float) -> None:
        if not self.active or self.chain is None or self.idx is None:
            return
        store = self.ctx.store
        if now - self.stamp > self.cfg.timeout or not store.owns(self, self.idx):
            self.active = False
            store.velocity[self.idx] = 0.0
            return
        q = store.position[self.idx]
        twist = self.twist
        if self.in_tip_frame:
            _, quat = self.chain.fk(q)
            rot = matrix_from_quat(quat)
            twist = np.concatenate([rot @ twist[:3], rot @ twist[3:]])
        jac = np.asarray(self.chain.jacobian(q))
        dq = jac.T @ np.linalg.solve(jac @ jac.T + DAMPING ** 2 * np.eye(6), twist)
        vmax = store.max_vel[self.idx]
        scale = np.max(np.abs(dq) / vmax)
        if scale > 1.0:
            dq = dq / scale
        new = np.clip(q + dq * dt, store.lower[self.idx], store.upper[self.idx])
        store.write(self.idx, new, (new - q) / dt if dt > 0 else np.zeros_like(q))
