# Fetch: one 7-DoF arm (its channel slot is configurable), diff-drive base, prismatic torso
# (shared/ROBOTS.md §3).
name: fetch
arms: [right]
base: diff
torso: true
head: true
limits:
  ee_step_m: 0.01
  ee_step_rad: 0.05
  base_max_vel: [0.5, 0.01, 1.0]  # diff drive: no lateral motion (vy is refused by the mapper)
  base_max_acc: [0.75, 0.01, 1.5] # controller: max_acceleration_x 0.75
  torso_range: [0.0, 0.386]
  torso_max_vel: 0.1
  head_max_vel: 1.0
timeouts:
  base: 0.2                  # the controller's own timeout is 0.25 s
  arm: 0.2
  gripper: 1.0
  torso: 0.2
  head: 0.5
