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
collision:                   # self-collision avoidance in the tracking IK and the simulator's trajectory check
  margin: 0.03               # m kept between the surfaces of every checked pair
  influence: 0.05            # m beyond the margin at which a pair enters the IK as a constraint
  # Capsules fitted by scripts/fit_collision_shapes.py to the vertices of fetch_description's collision
  # meshes (ZebraDevs/fetch_ros@0.8.3, meshes/*_collision.STL; gripper_link.STL) in the link frames of
  # ../shared/reference/urdf/fetch.urdf, whose joint origins urdf/fetch.urdf repeats (checked by the script):
  # the smallest enclosing capsule found (every vertex inside). Fingers: inside the gripper capsule's reach.
  shapes:
    base_link:               # base_link_collision.STL (14160 vertices), two halves
      - {capsule: [[-0.1974, -0.1291, 0.1968], [0.2439, -0.1291, 0.1968]], radius: 0.2091}
      - {capsule: [[0.2043, 0.1233, 0.2148], [-0.1843, 0.1308, 0.1667]], radius: 0.2167}
    torso_lift_link:         # torso_lift_link_collision.STL (3000 vertices)
      - {capsule: [[-0.0248, 0.0004, 0.0671], [-0.0248, 0.0004, 0.4784]], radius: 0.2005}
    head_pan_link:           # head_pan_link_collision.STL (6354 vertices)
      - {capsule: [[0.0156, 0.0, 0.0575], [0.1465, 0.0, 0.0575]], radius: 0.1480}
    head_tilt_link:          # head_tilt_link_collision.STL (2118 vertices)
      - {capsule: [[0.0065, -0.0892, 0.0070], [0.0065, 0.0891, 0.0070]], radius: 0.0659}
    shoulder_pan_link:       # shoulder_pan_link_collision.STL (3936 vertices)
      - {capsule: [[0.0001, 0.0001, 0.0188], [0.1075, -0.0393, 0.0467]], radius: 0.0847}
    shoulder_lift_link:      # shoulder_lift_link_collision.STL (2718 vertices)
      - {capsule: [[0.1308, -0.0093, 0.0011], [0.0022, 0.0369, 0.0001]], radius: 0.0726}
    upperarm_roll_link:      # upperarm_roll_link_collision.STL (2994 vertices)
      - {capsule: [[-0.0336, -0.0178, -0.0001], [0.1306, -0.0178, -0.0001]], radius: 0.0712}
    elbow_flex_link:         # elbow_flex_link_collision.STL (2916 vertices)
      - {capsule: [[0.0029, 0.0439, 0.0001], [0.1254, -0.0052, 0.0021]], radius: 0.0691}
    forearm_roll_link:       # forearm_roll_link_collision.STL (3000 vertices)
      - {capsule: [[-0.0043, 0.0011, -0.0006], [0.1240, -0.0831, -0.0001]], radius: 0.0600}
    wrist_flex_link:         # wrist_flex_link_collision.STL (2982 vertices)
      - {capsule: [[0.0, 0.0046, -0.0002], [0.0613, 0.0046, -0.0002]], radius: 0.0773}
    wrist_roll_link:         # wrist_roll_link_collision.STL (1560 vertices)
      - {sphere: [-0.0090, 0.0, 0.0], radius: 0.0539}
    gripper_link:            # gripper_link.STL (4518 vertices)
      - {capsule: [[-0.1160, 0.0, 0.0012], [-0.0700, 0.0, 0.0012]], radius: 0.0719}
  groups:
    hand: [wrist_flex_link, wrist_roll_link, gripper_link]
    forearm: [elbow_flex_link, forearm_roll_link, wrist_flex_link, wrist_roll_link, gripper_link]
    shoulder: [shoulder_pan_link, shoulder_lift_link]
    body: [base_link, torso_lift_link, head_pan_link, head_tilt_link]
  pairs:
    - [forearm, body]        # the hand and forearm off the base, the torso and the head
    - [hand, shoulder]       # within the arm: the wrist and gripper off the shoulder
  exclude: []
