description: The paper's best combination - VR controllers for the arms and grippers, the camera
  watching the operator's hips for the base and torso.
devices:
  vr:
    type: vr
    parts: [left_arm, right_arm, left_gripper, right_gripper]
    params: {gain: 1.0, gripper_mode: proportional}
  cam:
    type: vision
    parts: [base, torso]
    params:
      camera: realsense          # or ros:/camera; only the hips and ankles are used here
