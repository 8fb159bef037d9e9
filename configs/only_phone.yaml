description: Two phones, one per arm, each streaming its 6-DoF pose from its browser.
devices:
  phone_left:
    type: phone
    parts: [left_arm, left_gripper]
  phone_right:
    type: phone
    parts: [right_arm, right_gripper]
