# Fake controllers for Toyota HSR-B (hsrb4s): everything under /hsrb (shared/ROBOTS.md §2).
# The torso has no controller: torso_lift_joint mimics arm_lift_joint x 0.5 (from the URDF's <mimic>).
# Not simulated (no message package in Debian): /hsrb/gripper_controller/grasp and apply_force
# (tmc_control_msgs), /hsrb/omni_base_controller trajectories.
robot: hsr
urdf: hsrb.urdf
rate_hz: 100
frames: {odom: odom, base: base_footprint}
joint_states: {topic: /hsrb/joint_states, rate_hz: 50}
tf_rate_hz: 30
base:
  model: omni
  command: /hsrb/command_velocity
  odom: /hsrb/odom
  extra_odom: [/hsrb/wheel_odom]
  timeout: 0.5               # command_timeout default
  max_vel: [0.5, 0.5, 1.8]   # yaw_velocity_limit 1.8; the m/s limits are unpublished (assumed)
  max_acc: null
  odom_rate_hz: 50
controllers:
  /hsrb/arm_trajectory_controller:
    joints: [arm_lift_joint, arm_flex_joint, arm_roll_joint, wrist_flex_joint, wrist_roll_joint]
    commands: [command]
    actions: [follow_joint_trajectory]
    state: true
    goal_tolerance: 0.02     # HSR's tolerances are unpublished (assumed as Tiago's)
    goal_time: 1.0
  /hsrb/head_trajectory_controller:
    joints: [head_tilt_joint, head_pan_joint]   # tilt first, as in the controller yaml
    commands: [command]
    actions: [follow_joint_trajectory]
    state: true
    goal_tolerance: 0.02
    goal_time: 1.0
  /hsrb/gripper_controller:
    joints: [hand_motor_joint]  # -0.5 (closed, hsrb_interface) ... 1.2 (open)
    commands: [command]
    actions: [follow_joint_trajectory]
    state: false             # the real gripper controller publishes no state: read /hsrb/joint_states
    goal_tolerance: 0.05
    goal_time: 1.0
# "Ready": arm lifted 0.2 m (torso 0.1 m), flexed forward with the hand in front of the robot at about
# 0.8 m height; smallest singular value of the 5-joint Jacobian 0.2. Head slightly down, hand open.
initial_positions:
  arm_lift_joint: 0.2
  arm_flex_joint: -0.6
  arm_roll_joint: 0.0
  wrist_flex_joint: -0.95
  wrist_roll_joint: 0.0
  head_pan_joint: 0.0
  head_tilt_joint: -0.3
  hand_motor_joint: 1.0
camera:
  image: /hsrb/head_rgbd_sensor/rgb/image_raw
  info: /hsrb/head_rgbd_sensor/rgb/camera_info
  frame: head_rgbd_sensor_link   # the bundled URDF has no separate rgb frame
  width: 320
  height: 240
  rate_hz: 5
