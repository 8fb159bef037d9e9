"""Fetch: arm, torso and head take only FollowJointTrajectory actions, the gripper a GripperCommand
action (gap 0..0.1 m), the diff-drive base `/teleop/cmd_vel` (the teleop input of its mux); state
from `/joint_states` and `/odom` (shared/ROBOTS.md §3).

One arm (channel slot from the profile's `arms:`). `arm_controller: arm_with_torso` tracks the
torso + arm chain and sends both on `/arm_with_torso_controller` (torso commands then move the
torso joint of that chain). Lateral base velocity is refused, or turned into rotation with
`base_lateral: rotate`. Goals are sent at most at `goal_rate_hz` (each replaces the previous one;
the IK still steps every tick) with a trajectory horizon covering two goal periods.
"""

from .options import Spec
from .ros_io import GripperActionWriter, TrajectoryActionWriter
from .ros_robot import GripperPart, RosRobot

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
        "goal_rate_hz": (50.0, None),
    }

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
