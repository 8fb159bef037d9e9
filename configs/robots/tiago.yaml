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
  # publish: nonblocking     # never waits on a subscriber (one that stops reading is skipped and reported); `threads`: rospy writer threads
  # connect_timeout_s: 5.0
cameras:                     # recorded with --record (config/cameras.py); `telemoma sim --camera` publishes them
  head:                      # the Xtion/Astra head RGB-D camera (shared/ROBOTS.md §1.6)
    color: /xtion/rgb/image_raw/compressed
    depth: /xtion/depth/image_raw/compressedDepth
    frame: xtion_rgb_optical_frame
    width: 640
    height: 480
    rate_hz: 30
    min_rate_hz: 25
collision:                   # self-collision avoidance in the tracking IK and the simulator's safe_command
  margin: 0.03               # m kept between the surfaces of every checked pair
  influence: 0.05            # m beyond the margin at which a pair enters the IK as a constraint
  # Arm links 1-6: capsules fitted by scripts/fit_collision_shapes.py to the vertices of tiago_description's
  # collision meshes (pal-robotics/tiago_robot, meshes/arm/*_collision*.dae, with the left/right mirror
  # scales of ../shared/reference/urdf/tiago_dual.urdf, whose link frames urdf/tiago_dual.urdf repeats:
  # checked by the script), the smallest enclosing capsule found. Base, torso, head, arm 7 and the Robotiq
  # grippers (their meshes are not in the public packages read): from the project URDF's primitives,
  # written by hand (the box / cylinder each covers is named).
  shapes:                    # capsules/spheres in the link frame
    base_link:               # box 0.6 x 0.5 x 0.25 at z 0.05
      - {capsule: [[-0.15, 0.1, 0.05], [0.15, 0.1, 0.05]], radius: 0.15}
      - {capsule: [[-0.15, -0.1, 0.05], [0.15, -0.1, 0.05]], radius: 0.15}
    torso_fixed_link:        # box 0.23 x 0.3 x 0.6 at z 0.3
      - {capsule: [[0, 0, 0.13], [0, 0, 0.47]], radius: 0.15}
    torso_lift_link:         # box 0.25 x 0.4 x 0.3 at z -0.1 (the shoulders sit on its sides)
      - {capsule: [[0, -0.07, -0.1], [0, 0.07, -0.1]], radius: 0.13}
    head_2_link:             # box 0.15 x 0.2 x 0.2 at (0.05, 0.08, 0)
      - {sphere: [0.05, 0.08, 0], radius: 0.13}
    arm_left_1_link:  # arm_1_collision.dae (48 vertices)
      - {capsule: [[0.0061, 0.0046, -0.0040], [0.1287, -0.0444, 0.0295]], radius: 0.062}
    arm_left_2_link:  # arm_2_collision.dae (67 vertices)
      - {capsule: [[0.0411, -0.0006, 0.0010], [0.0027, 0.0054, -0.0213]], radius: 0.0633}
    arm_left_3_link:  # arm_3_collision.dae (47 vertices)
      - {capsule: [[-0.0201, 0.0044, 0.2236], [-0.0071, -0.0099, 0.0211]], radius: 0.0684}
    arm_left_4_link:  # arm_4_collision.dae (56 vertices)
      - {capsule: [[0.1522, -0.0157, -0.0330], [-0.0002, -0.0009, -0.0221]], radius: 0.0685}
    arm_left_5_link:  # arm_5_collision-wrist-2017.dae (58 vertices)
      - {capsule: [[0.0010, 0.0002, -0.1316], [0.0010, 0.0002, -0.0014]], radius: 0.0672}
    arm_left_6_link:  # arm_6_collision-wrist-2017.dae (48 vertices)
      - {capsule: [[-0.0335, 0.0019, -0.0014], [0.0016, -0.0001, -0.0016]], radius: 0.0422}
    arm_left_7_link: [{to: arm_left_tool_link, radius: 0.045}]
    gripper_left_base_link: [{capsule: [[0, 0, 0.02], [0, 0, 0.11]], radius: 0.05}]
    arm_right_1_link:  # arm_1_collision.dae (48 vertices)
      - {capsule: [[0.0061, 0.0046, 0.0040], [0.1287, -0.0444, -0.0295]], radius: 0.062}
    arm_right_2_link:  # arm_2_collision.dae (67 vertices)
      - {capsule: [[0.0411, -0.0006, -0.0010], [0.0027, 0.0054, 0.0213]], radius: 0.0633}
    arm_right_3_link:  # arm_3_collision.dae (47 vertices)
      - {capsule: [[-0.0201, 0.0044, -0.2236], [-0.0071, -0.0099, -0.0211]], radius: 0.0684}
    arm_right_4_link:  # arm_4_collision.dae (56 vertices)
      - {capsule: [[-0.1522, 0.0157, 0.0330], [0.0002, 0.0009, 0.0221]], radius: 0.0685}
    arm_right_5_link:  # arm_5_collision-wrist-2017.dae (58 vertices)
      - {capsule: [[-0.0010, -0.0002, 0.0014], [-0.0010, -0.0002, 0.1316]], radius: 0.0672}
    arm_right_6_link:  # arm_6_collision-wrist-2017.dae (48 vertices)
      - {capsule: [[0.0335, 0.0019, -0.0014], [-0.0016, -0.0001, -0.0016]], radius: 0.0422}
    arm_right_7_link: [{to: arm_right_tool_link, radius: 0.045}]
    gripper_right_base_link: [{capsule: [[0, 0, 0.02], [0, 0, 0.11]], radius: 0.05}]
  groups:
    left_arm: [arm_left_3_link, arm_left_4_link, arm_left_5_link, arm_left_6_link, arm_left_7_link,
               gripper_left_base_link]
    right_arm: [arm_right_3_link, arm_right_4_link, arm_right_5_link, arm_right_6_link, arm_right_7_link,
                gripper_right_base_link]
    left_shoulder: [arm_left_1_link, arm_left_2_link]
    right_shoulder: [arm_right_1_link, arm_right_2_link]
    left_wrist: [arm_left_6_link, arm_left_7_link, gripper_left_base_link]
    right_wrist: [arm_right_6_link, arm_right_7_link, gripper_right_base_link]
    left_upper: [arm_left_1_link, arm_left_2_link, arm_left_3_link]
    right_upper: [arm_right_1_link, arm_right_2_link, arm_right_3_link]
    body: [base_link, torso_fixed_link, torso_lift_link, head_2_link]
  pairs:
    - [left_arm, right_arm]
    - [left_arm, right_shoulder]
    - [right_arm, left_shoulder]
    - [left_arm, body]
    - [right_arm, body]
    - [left_wrist, left_upper]   # within one arm: the wrist and gripper off the upper arm and shoulder
    - [right_wrist, right_upper]
  exclude:                   # adjacent: the upper arm starts at the shoulder, next to the torso top
    - [arm_left_3_link, torso_lift_link]
    - [arm_right_3_link, torso_lift_link]
