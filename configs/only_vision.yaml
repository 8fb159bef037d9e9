description: One RGB-D camera watching the operator - hips drive the base, hands the arms,
  thumb-index distance the grippers, hip-ankle distance the torso.
devices:
  cam:
    type: vision
    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso]
    params:
      camera: realsense          # or ros:/camera (realsense2_camera topics), file:VIDEO (see devices/vision/params.py)
      reference: {countdown_s: 3.0}   # stand still facing the camera; both hands up for 1 s re-takes it
