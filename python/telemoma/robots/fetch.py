"""Fetch: arm, torso and head take only FollowJointTrajectory actions, the gripper a GripperCommand
action (gap 0..0.1 m), the diff-drive base `/teleop/cmd_vel` (the teleop input of its mux); state
from `/joint_states` and `/odom` (shared/ROBOTS.md §3).

One arm (channel slot from the profile's `arms:`). `arm_controller: arm_with_torso` tracks the
torso + arm chain and sends both on `/arm_with_torso_controller` (torso commands then move the
torso joint of that chain). Lateral base velocity is refused, or turned into rotation with
`base_lateral: rotate`. Arm goals go out at most at `goal_rate_hz` (default 100 Hz: every tick of
the 100 Hz loop, as a real Fetch's controllers and the simulator take), torso, head and gripper
goals at `aux_goal_rate_hz` (25 Hz): each goal replaces the previous one and makes the server
preempt, report and restart, so the parts that need no 100 Hz do not pay for it. The IK still steps
every tick; a held-back final target goes out on a later tick. Each goal's trajectory horizon covers
two of its periods.
`arm_controller: cartesian_twist` instead sends each tick's end-effector motion as a velocity on
`/arm_controller/cartesian_twist/command` (TwistStamped, in torso_lift_link; its tip is
wrist_roll_link, so the gripper_link motion is converted) and an empty frame_id to stop.

The base mux forwards `/cmd_vel` until told otherwise: like Fetch's joystick teleop, the interface
selects `/teleop/cmd_vel` on `/cmd_vel_mux/select` when the base starts moving and gives the
previous input back after `mux_release_s` without base commands (`mux_select: false` disables it).
"""

import dataclasses
import logging
import time
from typing import Any, Optional

import numpy as np

from ..channel.schema import Action
from ..frames import matrix_from_quat
from .base import RobotError
from .options import Spec
from .ros_io import GripperActionWriter, Requirement, Throttled, TrajectoryActionWriter, TwistWriter
from .ros_robot import GripperPart, RosRobot

log = logging.getLogger("telemoma.robot.fetch")

GRIPPER_OFFSET_M = 0.16645  # gripper_link along x of wrist_roll_link (fixed joint gripper_axis)

ARM_JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "upperarm_roll_joint", "elbow_flex_joint",
              "forearm_roll_joint", "wrist_flex_joint", "wrist_roll_joint"]


class FetchRobot(RosRobot):
    SPEC: Spec = {
        "joint_states": ("/joint_states", None),
        "odom": ("/odom", None),
        "arm_controller": ("arm", ("arm", "arm_with_torso", "cartesian_twist")),
        "cartesian_topic": ("/arm_controller/cartesian_twist/command", None),
        "cartesian_frame": ("base_link", None),  # any frame but "end_effector_frame" = the chain root
        "arm_action": ("/arm_controller/follow_joint_trajectory", None),
        "arm_torso_action": ("/arm_with_torso_controller/follow_joint_trajectory", None),
        "torso_action": ("/torso_controller/follow_joint_trajectory", None),
        "head_action": ("/head_controller/follow_joint_trajectory", None),
        "gripper_action": ("/gripper_controller/gripper_action", None),
        "gripper_max_effort": (10.0, None),  # the controller clamps max_effort to (0, 10]
        "gripper_closed": (0.0, None),
        "gripper_open": (0.1, None),
        "base_topic": ("/teleop/cmd_vel", None),
        "goal_rate_hz": (100.0, None),  # arm goals (the latency-critical ones)
        "aux_goal_rate_hz": (25.0, None),  # torso, head and gripper goals
        "mux_select": (True, None),
        "mux_service": ("/cmd_vel_mux/select", None),
        "mux_release_s": (1.0, None),
    }

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._select: Any = None
        self._mux_previous: Optional[str] = None
        self._mux_selected = False
        self._last_live = 0.0
        self._twist: Any = None
        self._twist_on = False
        self._twist_t: Optional[float] = None

    def _build(self, urdf: str) -> None:
        o = self.opt
        period = 1.0 / o["goal_rate_hz"]
        h = max(o["horizon_s"], 2.0 * period)

        aux = 1.0 / o["aux_goal_rate_hz"]

        def goals(ns: str, joints: list, every: float) -> Throttled:
            return Throttled(TrajectoryActionWriter(ns, joints, max(h, 2.0 * every)), every)

        side = self.profile.arms[0]
        with_torso = o["arm_controller"] == "arm_with_torso"
        if with_torso:
            joints = ["torso_lift_joint"] + ARM_JOINTS
            writer = goals(o["arm_torso_action"], joints, period)
            self._add_arm(side, self._chain(urdf, "arm_torso"), [(writer, joints)], torso_joint="torso_lift_joint")
            if self.profile.torso:
                self._torso_part("torso_lift_joint", coupled=side)
        elif o["arm_controller"] == "cartesian_twist":
            self._twist = self._writer(TwistWriter(o["cartesian_topic"], stamped=True, frame_id=o["cartesian_frame"]))
            self._add_arm(side, self._chain(urdf, "arm"), [])  # FK for the observation; no IK output
        else:
            self._add_arm(side, self._chain(urdf, "arm"), [(goals(o["arm_action"], ARM_JOINTS, period), ARM_JOINTS)])
        if self.profile.torso and not with_torso:
            self._torso_part("torso_lift_joint", goals(o["torso_action"], ["torso_lift_joint"], aux))
        gw = Throttled(GripperActionWriter(o["gripper_action"], o["gripper_max_effort"]), aux)
        self.grippers[side] = GripperPart(side, self._writer(gw), o["gripper_closed"], o["gripper_open"],
                                          ("l_gripper_finger_joint", "r_gripper_finger_joint"))
        if self.profile.head:
            names = ("head_pan_joint", "head_tilt_joint")
            self._head_part(goals(o["head_action"], list(names), aux), names, "head_pan_joint", "head_tilt_joint")
        self._base_part(o["base_topic"])
        if o["mux_select"]:
            import rospy

            from ..msgs import mux_select_srv

            try:
                srv = mux_select_srv()
            except ImportError as exc:
                raise RobotError(str(exc)) from exc
            self._select = rospy.ServiceProxy(o["mux_service"], srv)

    def requirements(self) -> list:
        reqs = super().requirements()
        if self._select is not None:
            reqs.append(Requirement("service", self._select.resolved_name))  # remapped like the proxy
        return reqs

    def _mux(self, take: bool) -> None:
        """Select our base input on the mux (take) or give the previous one back."""
        topic = self.opt["base_topic"] if take else (self._mux_previous or "/cmd_vel")
        try:
            resp = self._select(topic)
        except Exception as exc:  # a service failure must not stop the control loop
            self._warn_once("mux", "could not select %s on %s: %s", topic, self.opt["mux_service"], exc)
            return
        if take:
            prev = getattr(resp, "prev_topic", "")
            self._mux_previous = prev if prev and prev != topic else self._mux_previous
        self._mux_selected = take
        log.info("base mux %s: %s", self.opt["mux_service"], topic)

    def _apply_base(self, action: Action, extra: np.ndarray, dt: float) -> None:
        if self._select is not None:
            t = time.monotonic()
            live = ("base" in action.sources and not action.estopped and bool(np.any(action.base))) or bool(
                np.any(extra))
            if live:
                self._last_live = t
                if not self._mux_selected:
                    self._mux(True)
            elif self._mux_selected and t - self._last_live > self.opt["mux_release_s"]:
                self._mux(False)
        super()._apply_base(action, extra, dt)

    def apply(self, action: Action) -> None:
        if self._twist is None:
            super().apply(action)
            return
        t = action.stamp
        dt = 0.01 if self._twist_t is None else min(0.05, max(0.002, t - self._twist_t))
        self._twist_t = t
        side = self.profile.arms[0]
        act = action.arms.get(side)
        if act is not None and act.mode == "delta" and not action.estopped and np.all(np.isfinite(act.delta)):
            self._twist.send6(self._wrist_twist(act.delta / dt), frame_id=self.opt["cartesian_frame"])
            self._twist_on = True
            self._count(f"{side}_arm", act.stamp if act.stamp != self.arms[side].last_stamp else 0.0)
            self.arms[side].last_stamp = act.stamp
        elif self._twist_on:
            self._twist.send6(np.zeros(6), frame_id="")  # an empty frame_id stops the controller
            self._twist_on = False
        held = dict(action.arms)
        held.pop(side, None)  # the trackers stay idle: the controller does the IK
        super().apply(dataclasses.replace(action, arms=held))

    def _wrist_twist(self, v: np.ndarray) -> np.ndarray:
        """gripper_link twist -> wrist_roll_link twist (the controller's tip), in the root frame."""
        q = self._arm_q(self.arms[self.profile.arms[0]])
        if q is None:
            return np.zeros(6)
        _, quat = self.arms[self.profile.arms[0]].chain.fk(q)
        r = matrix_from_quat(quat) @ np.array([GRIPPER_OFFSET_M, 0.0, 0.0])  # wrist -> gripper, root frame
        out = v.copy()
        out[:3] = v[:3] - np.cross(v[3:], r)
        return out

    def stop(self) -> None:
        if self._twist is not None and self._twist_on and not self._stopped:
            try:
                self._twist.send6(np.zeros(6), frame_id="")
            except Exception:
                log.debug("final Cartesian stop failed", exc_info=True)
        if self._mux_selected and not self._stopped:
            super().stop()  # zero twists first, on our input, then hand the mux back
            try:
                self._select(self._mux_previous or "/cmd_vel")
            except Exception:
                log.debug("mux release at stop failed", exc_info=True)
            self._mux_selected = False
            return
        super().stop()
