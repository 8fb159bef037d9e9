description: One RGB-D camera watching the operator - hips drive the base, hands the arms,
  thumb-index distance the grippers, hip-ankle distance the torso.
devices:
  cam:
    type: vision
    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso]
