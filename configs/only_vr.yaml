description: VR controllers drive the whole body (paper's VR-only mode) - grips engage the arms,
  triggers the grippers, the left joystick the base and the right joystick the torso.
devices:
  vr:
    type: vr
    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso]
