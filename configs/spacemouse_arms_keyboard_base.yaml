description: A SpaceMouse for the arms and grippers (no mode switching to the base), the keyboard
  for the base and torso.
devices:
  mouse:
    type: spacemouse
    parts: [left_arm, right_arm, left_gripper, right_gripper]
    params:
      modes: [left_arm, right_arm]   # the side button switches between the arms only
  keys:
    type: keyboard
    parts: [base, torso, head]
