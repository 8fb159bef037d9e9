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

import logging

from .options import Spec
from .parts.base_mux import MuxBaseController, MuxService
from .parts.cartesian import CartesianArmController
from .rate_policy import Throttled
from .ros_robot import RosRobot
from .writers import GripperActionWriter, TrajectoryActionWriter, TwistWriter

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

    def _build(self, urdf: str) -> None:
        o = self.opt
        tp = self.transport
        period = 1.0 / o["goal_rate_hz"]
        h = max(o["horizon_s"], 2.0 * period)
        aux = 1.0 / o["aux_goal_rate_hz"]

        def goals(ns: str, joints: list, every: float) -> Throttled:
            return Throttled(TrajectoryActionWriter(ns, joints, max(h, 2.0 * every), tp), every)

        side = self.profile.arms[0]
        with_torso = o["arm_controller"] == "arm_with_torso"
        if with_torso:
            joints = ["torso_lift_joint"] + ARM_JOINTS
            writer = goals(o["arm_torso_action"], joints, period)
            self._add_arm(side, self._chain(urdf, "arm_torso"), [(writer, joints)], torso_joint="torso_lift_joint")
            if self.profile.torso:
                self._torso_part("torso_lift_joint", coupled=side)
        elif o["arm_controller"] == "cartesian_twist":
            twist = self._writer(TwistWriter(o["cartesian_topic"], stamped=True, frame_id=o["cartesian_frame"],
                                             transport=tp))
            self.arms[side] = CartesianArmController(self, side, self._chain(urdf, "arm"), twist,
                                                     o["cartesian_frame"], GRIPPER_OFFSET_M)
        else:
            self._add_arm(side, self._chain(urdf, "arm"), [(goals(o["arm_action"], ARM_JOINTS, period), ARM_JOINTS)])
        if self.profile.torso and not with_torso:
            self._torso_part("torso_lift_joint", goals(o["torso_action"], ["torso_lift_joint"], aux))
        gw = Throttled(GripperActionWriter(o["gripper_action"], o["gripper_max_effort"], tp), aux)
        self._gripper_part(side, gw, o["gripper_closed"], o["gripper_open"],
                           ("l_gripper_finger_joint", "r_gripper_finger_joint"))
        if self.profile.head:
            names = ("head_pan_joint", "head_tilt_joint")
            self._head_part(goals(o["head_action"], list(names), aux), names, "head_pan_joint", "head_tilt_joint")
        if o["mux_select"]:
            mux = self._writer(MuxService(tp, o["mux_service"]))
            self._base_part(o["base_topic"], MuxBaseController, service=mux, select_topic=o["base_topic"],
                            release_s=o["mux_release_s"])
        else:
            self._base_part(o["base_topic"])
