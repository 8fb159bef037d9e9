description: The camera for the arms and grippers, the keyboard for the base and torso.
devices:
  cam:
    type: vision
    parts: [left_arm, right_arm, left_gripper, right_gripper]
    params:
      camera: realsense          # or ros:/camera; hands drive the arms, the pinch the grippers
  keys:
    type: keyboard
    parts: [base, torso, head]
