"""The base controller node side: velocity command topic in, nav_msgs/Odometry out (pose and twist),
wheel joints turned for a differential drive."""

from typing import List, Optional

import numpy as np
import rospy
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry

from telemoma.frames import quat_from_yaw

from .base_model import BaseModel
from .config import BaseConfig
from .runtime import SimContext


class BaseController:
    def __init__(self, cfg: BaseConfig, ctx: SimContext, odom_frame: str, base_frame: str) -> None:
        self.cfg = cfg
        self.ctx = ctx
        self.model = BaseModel(cfg.model, cfg.max_vel, cfg.timeout, cfg.max_acc)
        self.odom_frame, self.base_frame = odom_frame, base_frame
        self.period = 1.0 / cfg.odom_rate_hz
        self._last_odom = 0.0
        self.wheel_idx: Optional[np.ndarray] = None
        if cfg.wheels is not None:
            self.wheel_idx = ctx.store.indices([cfg.wheels.left, cfg.wheels.right])
            ctx.store.claim(self, self.wheel_idx)
        self.pubs: List[rospy.Publisher] = []
        self.sub: Optional[rospy.Subscriber] = None
        self.exposed: List[str] = []

    def start(self) -> None:
        self.sub = rospy.Subscriber(self.cfg.command, Twist, self._on_twist, queue_size=1, tcp_nodelay=True)
        self.exposed.append(f"sub {self.cfg.command} geometry_msgs/Twist (timeout {self.cfg.timeout} s, "
                            f"{self.cfg.model})")
        for topic in (self.cfg.odom,) + tuple(self.cfg.extra_odom):
            self.pubs.append(rospy.Publisher(topic, Odometry, queue_size=5))
            self.exposed.append(f"pub {topic} nav_msgs/Odometry")

    def _on_twist(self, msg: Twist) -> None:
        with self.ctx.lock:
            try:
                self.model.command((msg.linear.x, msg.linear.y, msg.angular.z), self.ctx.now())
            except ValueError as exc:
                rospy.logwarn_throttle(1.0, f"base: ignored command on {self.cfg.command}: {exc}")

    def update(self, now: float, dt: float) -> None:
        self.model.step(now, dt)
        if self.wheel_idx is not None and self.cfg.wheels is not None:
            wl, wr = self.model.wheel_rates(self.cfg.wheels.radius, self.cfg.wheels.separation)
            rates = np.array([wl, wr])
            store = self.ctx.store
            store.write(self.wheel_idx, store.position[self.wheel_idx] + rates * dt, rates)

    def odom_message(self, now: float) -> Optional[Odometry]:
        if not self.ctx.due(now, self._last_odom, self.period):
            return None
        self._last_odom = now
        o = self.model.odom
        msg = Odometry()
        msg.header.stamp = rospy.Time.from_sec(now)
        msg.header.frame_id = self.odom_frame
        msg.child_frame_id = self.base_frame
        msg.pose.pose.position.x, msg.pose.pose.position.y = o.x, o.y
        q = quat_from_yaw(o.yaw)
        p = msg.pose.pose.orientation
        p.x, p.y, p.z, p.w = (float(v) for v in q)
        msg.twist.twist.linear.x, msg.twist.twist.linear.y, msg.twist.twist.angular.z = o.vx, o.vy, o.wz
        # small, honest covariances: the simulator's odometry has no drift
        for i in (0, 7, 14, 21, 28, 35):
            msg.pose.covariance[i] = 1e-6
            msg.twist.covariance[i] = 1e-6
        return msg

    def publish(self, msg: Odometry) -> None:
        for p in self.pubs:
            p.publish(msg)
