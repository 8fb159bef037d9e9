description: Two phones, one per arm, each streaming its 6-DoF pose from its browser.
devices:
  phone_left:
    type: phone
    parts: [left_arm, left_gripper]
    params: {port: 8443, silence_ms: 300, gain: 1.0}  # both phones share https://<host>:8443/phone
  phone_right:
    type: phone
    parts: [right_arm, right_gripper]
    params: {port: 8443, silence_ms: 300, gain: 1.0}  # both phones share https://<host>:8443/phone
