description: A scripted motion profile (no hardware) - both arms, grippers, base and torso.
devices:
  script:
    type: scripted
    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso]
    params:
      rate_hz: 50
      arm_velocity: [0.02, 0.0, 0.01, 0.0, 0.0, 0.0]
      base_twist: [0.1, 0.0, 0.1]
      torso_velocity: 0.01
      gripper_period: 4.0
