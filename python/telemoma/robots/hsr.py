"""Toyota HSR-B: everything under /hsrb (shared/ROBOTS.md §2).

One arm (its channel slot comes from the profile's `arms:`), tracked by a whole-body IK over
arm_lift + the 4 arm joints and, by default, a virtual planar base whose motion becomes a
`/hsrb/command_velocity` twist (the URDF has no base joints). The torso has no controller of its
own: torso_lift_joint follows arm_lift_joint x 0.5, so torso commands move arm_lift by twice the
requested height (and the arm target rises with it). The gripper is position-commanded on
hand_motor_joint with [0, 1] mapped onto [-0.5, 1.2] rad as hsrb_interface does; the head
controller takes tilt first.
"""

from .options import Spec
from .ros_robot import RosRobot
from .writers import TrajectoryWriter

ARM_JOINTS = ["arm_lift_joint", "arm_flex_joint", "arm_roll_joint", "wrist_flex_joint", "wrist_roll_joint"]


class HsrRobot(RosRobot):
    SPEC: Spec = {
        "joint_states": ("/hsrb/joint_states", None),
        "odom": ("/hsrb/odom", None),
        "arm_topic": ("/hsrb/arm_trajectory_controller/command", None),
        "gripper_topic": ("/hsrb/gripper_controller/command", None),
        "head_topic": ("/hsrb/head_trajectory_controller/command", None),
        "base_topic": ("/hsrb/command_velocity", None),
        "whole_body": (True, None),  # virtual planar base in the arm IK
        "gripper_closed": (-0.5, None),
        "gripper_open": (1.2, None),
    }

    def _build(self, urdf: str) -> None:
        o = self.opt
        h = o["horizon_s"]
        tp = self.transport
        side = self.profile.arms[0]
        chain = self._chain(urdf, "whole_body" if o["whole_body"] else "arm")
        self._add_arm(side, chain, [(TrajectoryWriter(o["arm_topic"], ARM_JOINTS, h, tp), ARM_JOINTS)],
                      torso_joint="arm_lift_joint", torso_scale=2.0)
        if self.profile.torso:
            self._torso_part("torso_lift_joint", coupled=side)
        gw = TrajectoryWriter(o["gripper_topic"], ["hand_motor_joint"], h, tp)
        self._gripper_part(side, gw, o["gripper_closed"], o["gripper_open"], ("hand_motor_joint",))
        if self.profile.head:
            names = ("head_tilt_joint", "head_pan_joint")
            self._head_part(TrajectoryWriter(o["head_topic"], names, h, tp), names, "head_pan_joint", "head_tilt_joint")
        self._base_part(o["base_topic"])
