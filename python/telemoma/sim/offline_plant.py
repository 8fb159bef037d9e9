"""A kinematic plant for the offline replay: the joint state and odometry that follow the commands,
on the replay's virtual clock. Joint commands (trajectory topics and FollowJointTrajectory goals) are
followed exactly (linear from the current desired position to the point over its time_from_start);
gripper goals move the gripper's joints the same way; base twists are integrated (sim.base_model,
with the simulator's timeout and limits). Joints, initial pose, topics and rates come from the
simulator's robot file (sim/robots/*.yaml), so an offline run starts where `telemoma sim` does."""

import math
from typing import Any, Dict, List

import numpy as np

from . import trajectory as tj
from .base_model import BaseModel
from .config import SimConfig
from .joints import JointStore
from .urdf_model import UrdfModel

GRIPPER_MOVE_S = 0.2


class KinematicPlant:
    def __init__(self, cfg: SimConfig, urdf_xml: str, bus: Any, clock: Any) -> None:
        self.cfg, self.bus, self.clock = cfg, bus, clock
        store = JointStore(UrdfModel.from_string(urdf_xml), cfg.initial_positions)  # the simulator's start
        self.model = store.model
        self.names: List[str] = list(store.names)
        self.index = {n: i for i, n in enumerate(self.names)}
        q0 = store.position.copy()
        self.traj: List[Any] = [tj.hold(clock.now(), q0[i:i + 1]) for i in range(len(self.names))]
        b = cfg.base
        self.base = BaseModel(b.model, b.max_vel, b.timeout, b.max_acc)
        self.period = 1.0 / cfg.joint_states_rate_hz
        self._grippers: Dict[str, Any] = {f"/{g.ns.strip('/')}/{g.action}/goal": g for g in cfg.grippers}
        self._last = clock.now()
        self.commands = 0
        bus.taps.append(self._on_command)

    def start(self) -> None:
        self._tick()

    def positions(self, t: float) -> np.ndarray:
        return np.array([tr.sample(t)[0][0] for tr in self.traj])

    def _move(self, joints: List[str], target: List[float], duration: float) -> None:
        t = self.clock.now()
        for j, v in zip(joints, target):
            i = self.index.get(j)
            if i is None:
                continue
            cur = self.traj[i].sample(t)[0]
            self.traj[i] = tj.Trajectory(t, cur, np.zeros(1), [max(duration, 0.0)], np.array([[float(v)]]), None)

    def _on_command(self, topic: str, msg: Any) -> None:
        self.commands += 1
        kind = msg._type
        if kind == "trajectory_msgs/JointTrajectory":
            self._trajectory(msg)
        elif kind == "control_msgs/FollowJointTrajectoryActionGoal":
            self._trajectory(msg.goal.trajectory)
        elif kind == "control_msgs/GripperCommandActionGoal":
            g = self._grippers.get(topic)
            if g is not None:
                share = float(msg.goal.command.position) / len(g.joints)
                self._move(list(g.joints), [share] * len(g.joints), GRIPPER_MOVE_S)
        elif kind == "geometry_msgs/Twist":
            self.base.command((msg.linear.x, msg.linear.y, msg.angular.z), self.clock.now())

    def _trajectory(self, msg: Any) -> None:
        if msg.points:
            pt = msg.points[-1]
            self._move(list(msg.joint_names), list(pt.positions), pt.time_from_start.to_sec())

    def _tick(self) -> None:
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import JointState

        t = self.clock.now()
        o = self.base.step(t, max(0.0, t - self._last))
        self._last = t
        every = self.model.resolve_mimics(dict(zip(self.names, self.positions(t).tolist())))
        js = JointState(name=list(every), position=list(every.values()), velocity=[0.0] * len(every))
        self.bus.deliver(self.cfg.joint_states_topic, js)
        odom = Odometry()
        odom.pose.pose.position.x, odom.pose.pose.position.y = o.x, o.y
        odom.pose.pose.orientation.z, odom.pose.pose.orientation.w = math.sin(o.yaw / 2), math.cos(o.yaw / 2)
        odom.twist.twist.linear.x, odom.twist.twist.linear.y, odom.twist.twist.angular.z = o.vx, o.vy, o.wz
        self.bus.deliver(self.cfg.base.odom, odom)
        self.clock.call_at(t + self.period, self._tick)
