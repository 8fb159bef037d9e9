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
  base: 0.15                 # the controller's own timeout is 0.25 s; 0.15 so that the base has stopped (odometry
                             # at rest) within 0.25 s of the last command, controller and odometry delays included
  arm: 0.2
  gripper: 1.0
  torso: 0.2
  head: 0.5
interface:                   # robots/fetch.py; every key is optional (the defaults are shown)
  arm_controller: arm        # arm_with_torso: one chain and one action for torso + arm;
                             # cartesian_twist: EE velocities on /arm_controller/cartesian_twist/command
  base_topic: /teleop/cmd_vel
  base_lateral: refuse       # or rotate: a lateral request turns the base instead
  mux_select: true           # select base_topic on /cmd_vel_mux/select while driving, as fetch_teleop does
  goal_rate_hz: 100.0        # arm FollowJointTrajectory goals per second (each preempts the previous);
                             # 100 = every tick of the 100 Hz loop (real Fetch and the simulator keep up)
  aux_goal_rate_hz: 25.0     # torso, head and gripper goals per second
  gripper_max_effort: 10.0   # N; the controller clamps to (0, 10]
  # joint_states: /joint_states
  # odom: /odom
  # arm_action: /arm_controller/follow_joint_trajectory
  # arm_torso_action: /arm_with_torso_controller/follow_joint_trajectory
  # torso_action: /torso_controller/follow_joint_trajectory
  # head_action: /head_controller/follow_joint_trajectory
  # gripper_action: /gripper_controller/gripper_action
  # gripper_closed: 0.0
  # gripper_open: 0.1
  # mux_service: /cmd_vel_mux/select
  # mux_release_s: 1.0
cameras:                     # recorded with --record (config/cameras.py); `telemoma sim --camera` publishes them
  head:                      # head_camera, openni2 with depth_registration (shared/ROBOTS.md §3.6): VGA at 15 Hz
    color: /head_camera/rgb/image_raw/compressed
    depth: /head_camera/depth_registered/image_raw/compressedDepth
    frame: head_camera_rgb_optical_frame
    width: 640
    height: 480
    rate_hz: 15
    min_rate_hz: 12
