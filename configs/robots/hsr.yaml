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
  base: 0.15                 # the controller's command_timeout is 0.5 s; 0.15 so that the base has stopped (odometry
                             # at rest) within 0.25 s of the last command, controller and odometry delays included
  arm: 0.2
  gripper: 1.0
  torso: 0.2
  head: 0.5
interface:                   # robots/hsr.py; every key is optional (the defaults are shown)
  whole_body: true           # arm IK with a virtual planar base -> /hsrb/command_velocity
  gripper_closed: -0.5       # hand_motor_joint range of hsrb_interface ([0, 1] -> [-0.5, 1.2] rad)
  gripper_open: 1.2
  horizon_s: 0.05
  # joint_states: /hsrb/joint_states
  # odom: /hsrb/odom
  # arm_topic: /hsrb/arm_trajectory_controller/command
  # gripper_topic: /hsrb/gripper_controller/command
  # head_topic: /hsrb/head_trajectory_controller/command
  # base_topic: /hsrb/command_velocity
cameras:                     # recorded with --record (config/cameras.py); `telemoma sim --camera` publishes them
  head:                      # head RGB-D (Xtion) (shared/ROBOTS.md §2.6)
    color: /hsrb/head_rgbd_sensor/rgb/image_rect_color/compressed
    depth: /hsrb/head_rgbd_sensor/depth_registered/image_rect_raw/compressedDepth
    frame: head_rgbd_sensor_link  # the bundled URDF has no separate rgb frame
    width: 640
    height: 480
    rate_hz: 30
    min_rate_hz: 25
  hand:                      # the wrist camera (colour only)
    color: /hsrb/hand_camera/image_raw/compressed
    frame: hand_camera_frame
    width: 640
    height: 480
    rate_hz: 30
    min_rate_hz: 25
collision:                   # self-collision avoidance in the tracking IK and the simulator's commands
  margin: 0.03
  influence: 0.05
  shapes:                    # capsules/spheres (link frame) fitted to urdf/hsrb.urdf's links
    base_link:               # cylinder r 0.215, 0.3 high
      - {capsule: [[-0.07, 0, 0.15], [0.07, 0, 0.15]], radius: 0.15}
      - {capsule: [[0, -0.07, 0.15], [0, 0.07, 0.15]], radius: 0.15}
    arm_flex_link:           # fitted (scripts/fit_collision_shapes.py) to hsr_meshes arm_v0/arm_flex.stl (366 vertices)
      - {capsule: [[-0.0007, 0.0087, 0.0037], [-0.0007, 0.0087, 0.2186]], radius: 0.0646}
    wrist_flex_link: [{sphere: [0, 0, 0], radius: 0.045}]
    wrist_roll_link: [{sphere: [0, 0, 0.015], radius: 0.045}]
    hand_palm_link: [{capsule: [[0, 0, -0.04], [0, 0, 0.06]], radius: 0.05}]
  groups:
    hand: [wrist_flex_link, wrist_roll_link, hand_palm_link]
  pairs:
    - [hand, base_link]
  # No pair within the arm: the hand cannot reach the arm links beyond its adjacent ones except in the
  # folded home pose, where the wrist sits 2.7 cm from arm_flex_link by design.
