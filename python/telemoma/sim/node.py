"""The fake-controller node of one robot: builds every controller from the robot's sim config, then ticks
them at rate_hz (integration) and publishes joint_states, controller states, odometry and tf."""

import os
import time
from typing import List, Optional

import rospy
from sensor_msgs.msg import JointState

from telemoma.paths import project_root

from ..rosnode import shutting_down
from .base_controller import BaseController
from .camera_proc import CameraProcess
from .collision_check import make_check
from .config import SimConfig
from .gripper_action import GripperActionController
from .joints import JointStore
from .jtc import JointTrajectoryController
from .muxes import CmdVelMux, TwistMux
from .runtime import SimContext
from .tf_publisher import TfPublisher
from .urdf_model import UrdfModel


def urdf_path(cfg: SimConfig) -> str:
    if os.path.isabs(cfg.urdf):
        return cfg.urdf
    base = os.environ.get("TELEMOMA_URDF_DIR") or os.path.join(project_root(), "urdf")
    return os.path.join(base, cfg.urdf)


class SimNode:
    def __init__(self, cfg: SimConfig, camera: bool = False, urdf_xml: Optional[str] = None,
                 set_description: bool = True, camera_sched: str = "batch") -> None:
        self.cfg = cfg
        if urdf_xml is None:
            path = urdf_path(cfg)
            if not os.path.isfile(path):
                raise FileNotFoundError(f"URDF {path} not found (set TELEMOMA_URDF_DIR or the config's urdf:)")
            with open(path, encoding="utf-8") as f:
                urdf_xml = f.read()
        self.urdf_xml = urdf_xml
        self.model = UrdfModel.from_string(urdf_xml)
        self.store = JointStore(self.model, cfg.initial_positions)
        self.ctx = SimContext(self.store, 1.0 / cfg.rate_hz)
        self.ctx.collision = make_check(urdf_xml, cfg.robot)
        self.want_camera = camera
        self.camera_sched = camera_sched
        self.set_description = set_description
        self.controllers = [JointTrajectoryController(c, self.ctx) for c in cfg.controllers]
        self.grippers = [GripperActionController(g, self.ctx) for g in cfg.grippers]
        self.base = BaseController(cfg.base, self.ctx, cfg.odom_frame, cfg.base_frame)
        self.twist_mux = TwistMux(cfg.twist_mux) if cfg.twist_mux else None
        self.cmd_vel_mux = CmdVelMux(cfg.cmd_vel_mux) if cfg.cmd_vel_mux else None
        self.cartesian = None
        self.cameras: Optional[CameraProcess] = None  # --camera: the cameras' own process
        self.tf: Optional[TfPublisher] = None
        self.js_pub: Optional[rospy.Publisher] = None
        self.js_names: List[str] = [j.name for j in self.model.movable()]
        self.exposed: List[str] = []

    def start(self) -> None:
        """Advertise everything (rospy must be initialised)."""
        if self.set_description:
            self._set_description()
        self.js_pub = rospy.Publisher(self.cfg.joint_states_topic, JointState, queue_size=5)
        self.exposed.append(f"pub {self.cfg.joint_states_topic} sensor_msgs/JointState")
        self.tf = TfPublisher(self.model, self.cfg.odom_frame, self.cfg.base_frame)
        self.tf.publish_static()
        self.exposed.append("pub /tf /tf_static tf2_msgs/TFMessage")
        parts: List[object] = [*self.controllers, *self.grippers, self.base]
        if self.twist_mux is not None:
            parts.append(self.twist_mux)
        if self.cmd_vel_mux is not None:
            parts.append(self.cmd_vel_mux)
        if self.cfg.cartesian_twist is not None:
            from .cartesian import CartesianTwistController

            ctrl = next(c for c in self.controllers if c.cfg.ns == self.cfg.cartesian_twist.controller)
            self.cartesian = CartesianTwistController(self.cfg.cartesian_twist, self.ctx, self.urdf_xml, ctrl)
            parts.append(self.cartesian)
        self.ctx.start()
        for p in parts:
            start = getattr(p, "start", None)
            if start is not None:
                start()
            self.exposed.extend(getattr(p, "exposed", []))
        if self.want_camera:
            self._start_cameras()

    def _start_cameras(self) -> None:
        """The cameras' own node (sim/camera_proc.py): the synthetic head camera and the robot profile's
        RGB-D streams (configs/robots/), if the robot has either."""
        from .config import config_path
        from .rgbd import robot_cameras

        if self.cfg.camera is None and not robot_cameras(self.cfg.robot):
            return
        name = rospy.get_name().rsplit("/", 1)[-1] + "_cameras"
        self.cameras = CameraProcess(self.cfg.path or config_path(self.cfg.robot), name, self.camera_sched)
        self.cameras.set_view(float(self.base.model.odom.yaw))
        self.cameras.start()
        self.exposed.extend(self.cameras.exposed)

    def _set_description(self) -> None:
        """/robot_description from the bundled URDF unless a real one is there. A bundled URDF of another
        robot left by an earlier simulator is stale and replaced."""
        current = rospy.get_param("/robot_description", None)
        if current is not None and current != self.urdf_xml and not _is_bundled(current):
            rospy.loginfo("sim: keeping the existing /robot_description")
            return
        rospy.set_param("/robot_description", self.urdf_xml)
        self._description_set = True
        self.exposed.append("param /robot_description (bundled URDF)")

    def tick(self, now: float, dt: float) -> None:
        states = []
        with self.ctx.lock:
            for c in self.controllers:
                c.update(now, dt)
            for g in self.grippers:
                g.update(now, dt)
            if self.cartesian is not None:
                self.cartesian.update(now, dt)
            self.base.update(now, dt)
            for c in self.controllers:
                m = c.state_message(now)
                if m is not None:
                    states.append((c.state_pub, m))
            odom = self.base.odom_message(now)
            positions = self.store.all_positions()
            velocities = self.store.all_velocities()
            odom_state = self.base.model.odom
        for pub, m in states:
            pub.publish(m)
        if odom is not None:
            self.base.publish(odom)
        self._publish_joint_states(now, positions, velocities)
        self._publish_tf(now, positions, odom_state)
        if self.cameras is not None:
            self.cameras.set_view(float(odom_state.yaw))  # the rendered view turns with the base

    _last_js = 0.0
    _last_tf = 0.0

    def _publish_joint_states(self, now: float, positions, velocities) -> None:
        if self.js_pub is None or not self.ctx.due(now, self._last_js, 1.0 / self.cfg.joint_states_rate_hz):
            return
        self._last_js = now
        msg = JointState(name=self.js_names, position=[positions.get(n, 0.0) for n in self.js_names],
                         velocity=[velocities.get(n, 0.0) for n in self.js_names])
        msg.header.stamp = rospy.Time.from_sec(now)
        self.js_pub.publish(msg)

    def _publish_tf(self, now: float, positions, odom) -> None:
        if self.tf is None or not self.ctx.due(now, self._last_tf, 1.0 / self.cfg.tf_rate_hz):
            return
        self._last_tf = now
        self.tf.publish(now, positions, odom)

    def spin(self) -> None:
        """Tick at rate_hz until rospy shuts down."""
        period = 1.0 / self.cfg.rate_hz
        last = self.ctx.now()
        next_wall = time.monotonic()
        while not rospy.is_shutdown():
            next_wall += period
            now = self.ctx.now()
            dt = min(max(now - last, 0.0), 5 * period)  # a stalled process does not teleport the robot
            last = now
            try:
                self.tick(now, dt)
            except Exception as exc:  # a bug in one part must not take the simulated robot away
                if shutting_down():  # topics (and /rosout) closed under this tick
                    break
                rospy.logerr_throttle(1.0, f"sim: tick failed: {exc!r}")
            delay = next_wall - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            else:
                next_wall = time.monotonic()  # overran: re-phase instead of bursting

    def stop(self) -> None:
        if self.cameras is not None:
            self.cameras.stop()
        for c in self.controllers:
            c.stop()
        self.ctx.stop()
        if self._description_set:  # leave no stale description for the next node on this master
            try:
                if rospy.get_param("/robot_description", None) == self.urdf_xml:
                    rospy.delete_param("/robot_description")
            except (KeyError, OSError):
                pass

    _description_set = False


def _is_bundled(xml: object) -> bool:
    base = os.environ.get("TELEMOMA_URDF_DIR") or os.path.join(project_root(), "urdf")
    if not isinstance(xml, str) or not os.path.isdir(base):
        return False
    for name in os.listdir(base):
        if name.endswith(".urdf"):
            with open(os.path.join(base, name), encoding="utf-8") as f:
                if f.read() == xml:
                    return True
    return False
