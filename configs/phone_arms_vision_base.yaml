description: Phones for the arms, the camera watching the operator for the base and torso
  (phones cannot drive the base, paper appendix B).
devices:
  phone_left:
    type: phone
    parts: [left_arm, left_gripper]
    params: {port: 8443, silence_ms: 300, gain: 1.0}  # both phones share https://<host>:8443/phone
  phone_right:
    type: phone
    parts: [right_arm, right_gripper]
    params: {port: 8443, silence_ms: 300, gain: 1.0}  # both phones share https://<host>:8443/phone
  cam:
    type: vision
    parts: [base, torso]
    params:
      camera: realsense          # or ros:/camera; only the hips and ankles are used here
