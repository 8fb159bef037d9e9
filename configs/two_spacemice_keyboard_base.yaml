description: One SpaceMouse per arm, the keyboard for the base and torso.
devices:
  mouse_left:
    type: spacemouse
    parts: [left_arm, left_gripper]
    params: {index: 0}          # enumeration order; pin with path: /dev/hidrawN if it matters
  mouse_right:
    type: spacemouse
    parts: [right_arm, right_gripper]
    params: {index: 1}
  keys:
    type: keyboard
    parts: [base, torso, head]
