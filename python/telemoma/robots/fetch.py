"""Fetch: arm, torso and head take only FollowJointTrajectory actions, the gripper a GripperCommand
action (gap 0..0.1 m), the diff-drive base `/teleop/cmd_vel` (the teleop input of its mux); state
from `/joint_states` and `/odom` (shared/ROBOTS.md §3).

One arm (channel slot from the profile's `arms:`). `arm_controller: arm_with_torso` tracks the
torso + arm chain and sends both on `/arm_with_torso_controller` (torso commands then move the
torso joint of that chain). Lateral base velocity is refused, or turned into rotation with
`base_lateral: rotate`. Goals are sent at most at `goal_rate_hz` (each replaces the previous one;
the IK still steps every tick) with a trajectory horizon covering two goal periods.

The base mux forwards `/cmd_vel` until told otherwise: like Fetch's joystick teleop, the interface
selects `/teleop/cmd_vel` on `/cmd_vel_mux/select` when the base starts moving and gives the
previous input back after `mux_release_s` without base commands (`mux_select: false` disables it).
"""

import logging
import time
from typing import Any, Optional

import numpy as np

from ..channel.schema import Action
from .base import RobotError
from .options import Spec
from .ros_io import GripperActionWriter, Requirement, TrajectoryActionWriter
from .ros_robot import GripperPart, RosRobot

log = logging.getLogger("telemoma.robot.fetch")

ARM_JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "upperarm_roll_joint", "elbow_flex_joint",
              "forearm_roll_joint", "wrist_flex_joint", "wrist_roll_joint"]


class FetchRobot(RosRobot):
    SPEC: Spec = {
        "joint_states": ("/joint_states", None),
        "odom": ("/odom", None),
        "arm_controller": ("arm", ("arm", "arm_with_torso")),
        "arm_action": ("/arm_controller/follow_joint_trajectory", None),
        "arm_torso_action": ("/arm_with_torso_controller/follow_joint_trajectory", None),
        "torso_action": ("/torso_controller/follow_joint_trajectory", None),
        "head_action": ("/head_controller/follow_joint_trajectory", None),
        "gripper_action": ("/gripper_controller/gripper_action", None),
        "gripper_max_effort": (10.0, None),  # the controller clamps max_effort to (0, 10]
        "gripper_closed": (0.0, None),
        "gripper_open": (0.1, None),
        "base_topic": ("/teleop/cmd_vel", None),
        "goal_rate_hz": (100.0, None),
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

    def _build(self, urdf: str) -> None:
        o = self.opt
        rate_div = max(1, int(round(100.0 / o["goal_rate_hz"])))
        h = max(o["horizon_s"], 2.0 / o["goal_rate_hz"])
        side = self.profile.arms[0]
        with_torso = o["arm_controller"] == "arm_with_torso"
        if with_torso:
            joints = ["torso_lift_joint"] + ARM_JOINTS
            writer = TrajectoryActionWriter(o["arm_torso_action"], joints, h)
            self._add_arm(side, self._chain(urdf, "arm_torso"), [(writer, joints)], torso_joint="torso_lift_joint",
                          rate_div=rate_div)
            if self.profile.torso:
                self._torso_part("torso_lift_joint", coupled=side)
        else:
            writer = TrajectoryActionWriter(o["arm_action"], ARM_JOINTS, h)
            self._add_arm(side, self._chain(urdf, "arm"), [(writer, ARM_JOINTS)], rate_div=rate_div)
            if self.profile.torso:
                self._torso_part("torso_lift_joint",
                                 TrajectoryActionWriter(o["torso_action"], ["torso_lift_joint"], h))
        gw = GripperActionWriter(o["gripper_action"], o["gripper_max_effort"])
        self.grippers[side] = GripperPart(side, self._writer(gw), o["gripper_closed"], o["gripper_open"],
                                          ("l_gripper_finger_joint", "r_gripper_finger_joint"))
        if self.profile.head:
            names = ("head_pan_joint", "head_tilt_joint")
            self._head_part(TrajectoryActionWriter(o["head_action"], names, h), names, "head_pan_joint",
                            "head_tilt_joint")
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
            reqs.append(Requirement("service", self.opt["mux_service"]))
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

    def stop(self) -> None:
        if self._mux_selected and not self._stopped:
            super().stop()  # zero twists first, on our input, then hand the mux back
            try:
                self._select(self._mux_previous or "/cmd_vel")
            except Exception:
                log.debug("mux release at stop failed", exc_info=True)
            self._mux_selected = False
            return
        super().stop()
