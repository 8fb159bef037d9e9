description: One SpaceMouse with mode switching (side button cycles left arm, right arm, base, torso).
devices:
  mouse:
    type: spacemouse
    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso]
    params:
      index: 0                  # the first SpaceMouse found (or path: /dev/hidrawN)
      dead_zone: 0.08
      gains: {arm_linear: 0.1, arm_angular: 0.5, base_linear: 0.3, base_angular: 0.6, torso: 0.05}
      buttons: {mode: 0, gripper: 1}   # left side button cycles the part, right toggles the gripper
