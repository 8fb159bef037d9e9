# Fake controllers for PAL Tiago++ (tiago_dual, omni base, Robotiq 2F-85 grippers as on TeleMoMa's robot).
# Names, joints and timeouts: shared/ROBOTS.md §1. Interfaces marked UNCONFIRMED there are PAL-internal;
# the simulator serves them with the plain controller's behaviour, plus the self-collision check of the safe_ inputs
# (sim/collision_check.py, the IK's margin).
robot: tiago
urdf: tiago_dual.urdf
rate_hz: 100                 # integration tick
frames: {odom: odom, base: base_footprint}
joint_states: {topic: /joint_states, rate_hz: 50}
tf_rate_hz: 30
base:
  model: omni
  command: /mobile_base_controller/cmd_vel
  odom: /mobile_base_controller/odom
  timeout: 0.25              # cmd_vel_timeout of the omni and diff controllers
  max_vel: [1.0, 1.0, 1.396] # lin x, lin y (m/s), ang z (80 deg/s)
  max_acc: null              # null: commands take effect at once (set [ax, ay, aw] to model ramps)
  odom_rate_hz: 50
twist_mux:                   # tiago_bringup twist_mux: every input times out after 0.5 s
  output: /mobile_base_controller/cmd_vel
  topics:
    - {name: navigation, topic: /nav_vel, priority: 10, timeout: 0.5}
    - {name: joystick, topic: /joy_vel, priority: 100, timeout: 0.5}
    - {name: keyboard, topic: /key_vel, priority: 90, timeout: 0.5}
    - {name: tablet, topic: /tab_vel, priority: 100, timeout: 0.5}
    - {name: marker, topic: /marker_vel, priority: 99, timeout: 0.5}
    - {name: phone, topic: /phone_vel, priority: 98, timeout: 0.5}
    - {name: rviz_joy, topic: /rviz_joy_vel, priority: 95, timeout: 0.5}
    - {name: servoing, topic: /servoing_cmd_vel, priority: 20, timeout: 0.5}
  locks:                     # std_msgs/Bool; while true, inputs at or below `priority` are blocked.
    # The lock topic names are PAL's; their priorities/timeouts are UNCONFIRMED (values as twist_mux examples).
    - {name: pause_navigation, topic: /pause_navigation, priority: 10, timeout: 0.0}
    - {name: stop_closing_loop, topic: /stop_closing_loop, priority: 20, timeout: 0.0}
    - {name: joy_priority, topic: /joy_priority, priority: 100, timeout: 0.0}
controllers:
  /arm_left_controller:
    joints: [arm_left_1_joint, arm_left_2_joint, arm_left_3_joint, arm_left_4_joint, arm_left_5_joint,
             arm_left_6_joint, arm_left_7_joint]
    commands: [command, safe_command]
    actions: [follow_joint_trajectory, /safe_arm_left_controller/follow_joint_trajectory]
    state: true
    goal_tolerance: 0.02     # joint_trajectory_controllers.yaml
    goal_time: 0.6
  /arm_right_controller:
    joints: [arm_right_1_joint, arm_right_2_joint, arm_right_3_joint, arm_right_4_joint, arm_right_5_joint,
             arm_right_6_joint, arm_right_7_joint]
    commands: [command, safe_command]
    actions: [follow_joint_trajectory, /safe_arm_right_controller/follow_joint_trajectory]
    state: true
    goal_tolerance: 0.02
    goal_time: 0.6
  /torso_controller:
    joints: [torso_lift_joint]
    commands: [command, safe_command]
    actions: [follow_joint_trajectory]
    state: true
    goal_tolerance: 0.02
    goal_time: 0.6
  /head_controller:
    joints: [head_1_joint, head_2_joint]
    commands: [command]
    actions: [follow_joint_trajectory]
    state: true
    goal_tolerance: 0.02
    goal_time: 0.6
  /gripper_left_controller:
    joints: [gripper_left_finger_joint]   # 0.0 open ... 0.8 closed (2F-85)
    commands: [command]
    actions: [follow_joint_trajectory]
    state: true
    goal_tolerance: 0.02
    goal_time: 0.6
    grasp_services: {grasp: 0.8, release: 0.0}   # std_srvs/Empty grasp / release, as PAL's wrapper
  /gripper_right_controller:
    joints: [gripper_right_finger_joint]
    commands: [command]
    actions: [follow_joint_trajectory]
    state: true
    goal_tolerance: 0.02
    goal_time: 0.6
    grasp_services: {grasp: 0.8, release: 0.0}
# "Ready": both tool frames 0.5 m in front of torso_lift_link, 0.25 m to the side, 0.15 m below it,
# tool x axis pointing forward; smallest Jacobian singular value > 0.2 (far from singular), every joint
# at least 9 % of its range inside its limits. Torso mid-range, head looking slightly down, grippers open.
initial_positions:
  torso_lift_joint: 0.15
  head_1_joint: 0.0
  head_2_joint: -0.3
  arm_left_1_joint: 0.681
  arm_left_2_joint: -0.064
  arm_left_3_joint: 1.44
  arm_left_4_joint: 2.044
  arm_left_5_joint: 1.725
  arm_left_6_joint: 1.165
  arm_left_7_joint: -0.095
  arm_right_1_joint: 0.714
  arm_right_2_joint: -0.553
  arm_right_3_joint: 1.769
  arm_right_4_joint: 2.005
  arm_right_5_joint: -1.351
  arm_right_6_joint: -1.048
  arm_right_7_joint: 0.445
  gripper_left_finger_joint: 0.0
  gripper_right_finger_joint: 0.0
camera:
  image: /xtion/rgb/image_raw
  info: /xtion/rgb/camera_info
  frame: xtion_rgb_optical_frame
  width: 320
  height: 240
  rate_hz: 5
