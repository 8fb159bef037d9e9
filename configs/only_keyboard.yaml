description: The keyboard drives everything, one key per degree of freedom.
devices:
  keys:
    type: keyboard
    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso, head]
