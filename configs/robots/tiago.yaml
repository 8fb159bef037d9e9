# PAL Tiago++ (tiago_dual) with the omni base, as TeleMoMa's real robot. Limits from the robot's
# controller configuration (shared/ROBOTS.md §1), reduced for teleoperation where noted.
name: tiago
arms: [left, right]
base: omni
torso: true
head: true
limits:
  ee_step_m: 0.01            # 1 m/s at 100 Hz: a tick never moves the target further
  ee_step_rad: 0.05
  base_max_vel: [0.5, 0.5, 1.0]   # controller allows 1.0 m/s and 80 deg/s
  base_max_acc: [0.7, 0.7, 1.5]   # omni controller: 0.7 m/s^2
  torso_range: [0.05, 0.30]       # joint 0..0.35; TeleMoMa clips to 0.05..0.30
  torso_max_vel: 0.07
  head_max_vel: 1.0
timeouts:
  base: 0.2                  # the controller's own cmd_vel_timeout is 0.25 s
  arm: 0.2
  gripper: 1.0
  torso: 0.2
  head: 0.5
