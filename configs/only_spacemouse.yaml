description: One SpaceMouse with mode switching (side button cycles left arm, right arm, base, torso).
devices:
  mouse:
    type: spacemouse
    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso]
