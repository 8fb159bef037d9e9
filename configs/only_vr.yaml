description: VR controllers drive the whole body (paper's VR-only mode) - grips engage the arms,
  triggers the grippers, the left joystick the base and the right joystick the torso.
devices:
  vr:
    type: vr
    parts: [left_arm, right_arm, left_gripper, right_gripper, base, torso]
    params:
      gain: 1.0                  # robot metres per hand metre (rot_gain: radians per radian)
      gripper_mode: proportional # or toggle: each trigger click opens/closes
      base_max_vel: [0.3, 0.3, 0.6]  # full stick: vx, vy (m/s), wz (rad/s)
      torso_speed: 0.05          # m/s at full right stick
