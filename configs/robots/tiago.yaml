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
  base: 0.15                 # the controller's own cmd_vel_timeout is 0.25 s; 0.15 so that the base has stopped (odometry
                             # at rest) within 0.25 s of the last command, controller and odometry delays included
  arm: 0.2
  gripper: 1.0
  torso: 0.2
  head: 0.5
interface:                   # robots/tiago.py; every key is optional (the defaults are shown)
  arm_command: safe_command  # the real robot's checked path; `command`: the raw controller topic
  torso_command: safe_command
  gripper: robotiq-2f-85     # robotiq-2f-140, or pal-gripper (/parallel_gripper_{side}_controller, 0..0.09 m)
  base_output: twist_mux     # twist_mux_topic (priority 90: above navigation, below the joystick/tablet);
                             # `direct`: cmd_vel_topic, bypassing the mux as TeleMoMa did
  twist_mux_topic: /key_vel
  whole_body: ""             # "left" or "right": that arm's IK also moves the torso
  horizon_s: 0.05            # time_from_start of each tick's one-point trajectory
  # joint_states: /joint_states
  # odom: /mobile_base_controller/odom
  # arm_topic: /arm_{side}_controller/{command}
  # torso_topic: /torso_controller/{command}
  # head_topic: /head_controller/command
  # gripper_topic: ""        # default: the gripper type's controller
  # cmd_vel_topic: /mobile_base_controller/cmd_vel
  # publish: sync            # `queued`: rospy writer threads (slower, never blocks on a stalled link)
  # connect_timeout_s: 5.0
cameras:                     # recorded with --record (robots/cameras.py); `telemoma sim --camera` publishes them
  head:                      # the Xtion/Astra head RGB-D camera (shared/ROBOTS.md §1.6)
    color: /xtion/rgb/image_raw/compressed
    depth: /xtion/depth/image_raw/compressedDepth
    frame: xtion_rgb_optical_frame
    width: 640
    height: 480
    rate_hz: 30
    min_rate_hz: 25
