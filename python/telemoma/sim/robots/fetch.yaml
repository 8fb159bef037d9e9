# Fake controllers for Fetch (shared/ROBOTS.md §3): robot_controllers serve only actions for the arm,
# torso and head (no command or state topics; read /joint_states). arm_with_torso_controller shares joints
# with arm_controller and torso_controller: a goal on one preempts the others, as the controller manager
# stops conflicting controllers.
robot: fetch
urdf: fetch.urdf
rate_hz: 100
frames: {odom: odom, base: base_link}   # the URDF has no base_footprint; /odom's child is base_link
joint_states: {topic: /joint_states, rate_hz: 50}
tf_rate_hz: 30
base:
  model: diff
  command: /base_controller/command
  odom: /odom
  timeout: 0.25
  max_vel: [1.0, 0.0, 4.5]   # max_velocity_x (bringup), max_velocity_r (default)
  max_acc: null
  odom_rate_hz: 50
  wheels: {left: l_wheel_joint, right: r_wheel_joint, radius: 0.0613, separation: 0.37476}
cmd_vel_mux:                 # topic_tools mux cmd_vel_mux: base_controller/command <- /cmd_vel, /teleop/cmd_vel
  name: /cmd_vel_mux
  output: /base_controller/command
  inputs: [/cmd_vel, /teleop/cmd_vel]
controllers:
  /arm_controller:
    joints: [shoulder_pan_joint, shoulder_lift_joint, upperarm_roll_joint, elbow_flex_joint, forearm_roll_joint,
             wrist_flex_joint, wrist_roll_joint]
    commands: []
    actions: [follow_joint_trajectory]
    state: false
    goal_tolerance: 0.02     # robot_controllers' defaults are not in ROBOTS.md (assumed)
    goal_time: 1.0
  /arm_with_torso_controller:
    joints: [torso_lift_joint, shoulder_pan_joint, shoulder_lift_joint, upperarm_roll_joint, elbow_flex_joint,
             forearm_roll_joint, wrist_flex_joint, wrist_roll_joint]
    commands: []
    actions: [follow_joint_trajectory]
    state: false
    goal_tolerance: 0.02
    goal_time: 1.0
  /torso_controller:
    joints: [torso_lift_joint]
    commands: []
    actions: [follow_joint_trajectory]
    state: false
    goal_tolerance: 0.01
    goal_time: 1.0
  /head_controller:
    joints: [head_pan_joint, head_tilt_joint]
    commands: []
    actions: [follow_joint_trajectory]
    state: false
    goal_tolerance: 0.02
    goal_time: 1.0
grippers:
  /gripper_controller:
    action: gripper_action   # control_msgs/GripperCommandAction; position = gap (m) = l + r finger
    joints: [l_gripper_finger_joint, r_gripper_finger_joint]
    gap: [0.0, 0.1]          # ParallelGripperController clamps to [0, 0.1]
    max_effort: 10.0         # clamps max_effort to (0, 10]
    tolerance: 0.002
cartesian_twist:
  topic: /arm_controller/cartesian_twist/command   # geometry_msgs/TwistStamped
  root: torso_lift_link
  tip: wrist_roll_link
  timeout: 0.5
  controller: /arm_controller    # the joints it drives (preempts trajectories on them)
# "Ready": gripper_link 0.6 m in front of torso_lift_link at its height, gripper level and forward;
# smallest Jacobian singular value 0.2, every joint >= 11 % of its range inside its limits.
initial_positions:
  torso_lift_joint: 0.19
  shoulder_pan_joint: 1.094
  shoulder_lift_joint: 0.919
  upperarm_roll_joint: -0.513
  elbow_flex_joint: 1.725
  forearm_roll_joint: 1.272
  wrist_flex_joint: -1.497
  wrist_roll_joint: 1.158
  head_pan_joint: 0.0
  head_tilt_joint: 0.3
  l_gripper_finger_joint: 0.05
  r_gripper_finger_joint: 0.05
camera:
  image: /head_camera/rgb/image_raw
  info: /head_camera/rgb/camera_info
  frame: head_camera_rgb_optical_frame
  width: 320
  height: 240
  rate_hz: 5
