description: One SpaceMouse per arm, the keyboard for the base and torso.
devices:
  mouse_left:
    type: spacemouse
    parts: [left_arm, left_gripper]
  mouse_right:
    type: spacemouse
    parts: [right_arm, right_gripper]
  keys:
    type: keyboard
    parts: [base, torso, head]
