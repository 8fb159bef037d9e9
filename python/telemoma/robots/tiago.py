"""PAL Tiago++ (tiago_dual): both arms, torso and head on JointTrajectory controllers, grippers
(Robotiq 2F-85/140 or the PAL parallel gripper), omni base through twist_mux (shared/ROBOTS.md §1).

Defaults follow the real robot: arms and torso on `safe_command` (PAL's checked path; `command`
by option), the base on twist_mux's `key_vel` input. key_vel (priority 90) ranks above navigation
(nav_vel, 10) so teleoperation overrides autonomy, and below the on-board joystick and the
tablet/phone inputs (joy_vel/tab_vel 100, marker_vel 99, phone_vel 98), so a person standing next
to the robot with its gamepad can always take over. `base_output: direct` publishes
`/mobile_base_controller/cmd_vel` as TeleMoMa did, bypassing the mux.
"""

from typing import Any

from .options import Spec
from .ros_robot import RosRobot
from .writers import TrajectoryWriter

# gripper type -> (topic pattern, joint in the command, closed, open, state joints, state scale)
GRIPPERS = {
    "robotiq-2f-85": ("/gripper_{side}_controller/command", "gripper_{side}_finger_joint", 0.8, 0.0,
                      ("gripper_{side}_finger_joint",), 1.0),
    "robotiq-2f-140": ("/gripper_{side}_controller/command", "gripper_{side}_finger_joint", 0.7, 0.0,
                       ("gripper_{side}_finger_joint",), 1.0),
    # The wrapper ignores the joint name in commands; its value is the total opening (2 x finger).
    "pal-gripper": ("/parallel_gripper_{side}_controller/command", "parallel_gripper_joint", 0.0, 0.09,
                    ("gripper_{side}_right_finger_joint", "gripper_{side}_left_finger_joint"), 1.0),
}


class TiagoRobot(RosRobot):
    SPEC: Spec = {
        "joint_states": ("/joint_states", None),
        "odom": ("/mobile_base_controller/odom", None),
        "arm_command": ("safe_command", ("safe_command", "command")),
        "torso_command": ("safe_command", ("safe_command", "command")),
        "arm_topic": ("/arm_{side}_controller/{command}", None),
        "torso_topic": ("/torso_controller/{command}", None),
        "head_topic": ("/head_controller/command", None),
        "gripper": ("robotiq-2f-85", tuple(GRIPPERS)),
        "gripper_topic": ("", None),  # default: the gripper type's controller
        "whole_body": ("", ("", "left", "right")),  # this arm's IK also moves the torso
        "base_output": ("twist_mux", ("twist_mux", "direct")),
        "twist_mux_topic": ("/key_vel", None),
        "cmd_vel_topic": ("/mobile_base_controller/cmd_vel", None),
    }

    def _build(self, urdf: str) -> None:
        o = self.opt
        h = o["horizon_s"]
        tp = self.transport
        wb = o["whole_body"]
        torso_writer = None
        if self.profile.torso:
            torso_writer = TrajectoryWriter(o["torso_topic"].format(command=o["torso_command"]),
                                            ["torso_lift_joint"], h, tp)
            self._torso_part("torso_lift_joint", torso_writer)
        for side in self.profile.arms:
            chain = self._chain(urdf, f"{side}_torso" if wb == side else side)
            arm_joints = [f"arm_{side}_{i}_joint" for i in range(1, 8)]
            outputs: list = [(TrajectoryWriter(o["arm_topic"].format(side=side, command=o["arm_command"]),
                                               arm_joints, h, tp), arm_joints)]
            if wb == side and torso_writer is not None:
                # The whole-body arm's torso joint goes to the torso controller.
                outputs.append((torso_writer, ["torso_lift_joint"]))
            self._add_arm(side, chain, outputs, torso_joint="torso_lift_joint" if wb == side else None)
            topic, joint, closed, opened, state, scale = GRIPPERS[o["gripper"]]
            gw = TrajectoryWriter((o["gripper_topic"] or topic).format(side=side), [joint.format(side=side)], h, tp)
            self._gripper_part(side, gw, closed, opened, [s.format(side=side) for s in state], scale)
        if wb and self.torso is not None:
            self.torso.coupled = wb
        if self.profile.head:
            names = ("head_1_joint", "head_2_joint")
            self._head_part(TrajectoryWriter(o["head_topic"], names, h, tp), names, "head_1_joint", "head_2_joint")
        topic = o["twist_mux_topic"] if o["base_output"] == "twist_mux" else o["cmd_vel_topic"]
        self._base_part(topic)

    def describe(self) -> Any:
        return {"arms": {s: [w.topic for w, _ in a.outputs] for s, a in self.arms.items()},
                "base": self.base.writer.topic if self.base else None}
