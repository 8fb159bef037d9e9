# Toyota HSR-B (hsrb4s): one arm (its channel slot is configurable), omni base, torso coupled to
# arm_lift_joint (shared/ROBOTS.md §2).
name: hsr
arms: [right]
base: omni
torso: true
head: true
limits:
  ee_step_m: 0.01
  ee_step_rad: 0.05
  base_max_vel: [0.3, 0.3, 1.0]   # real m/s limits are unpublished; yaw limit 1.8 rad/s
  base_max_acc: [0.5, 0.5, 1.0]
  torso_range: [0.0, 0.345]       # torso_lift_joint = 0.5 * arm_lift_joint
  torso_max_vel: 0.1
  head_max_vel: 1.0
timeouts:
  base: 0.2                  # the controller's command_timeout is 0.5 s
  arm: 0.2
  gripper: 1.0
  torso: 0.2
  head: 0.5
