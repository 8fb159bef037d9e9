description: Phones for the arms, the camera watching the operator for the base and torso
  (phones cannot drive the base, paper appendix B).
devices:
  phone_left:
    type: phone
    parts: [left_arm, left_gripper]
  phone_right:
    type: phone
    parts: [right_arm, right_gripper]
  cam:
    type: vision
    parts: [base, torso]
