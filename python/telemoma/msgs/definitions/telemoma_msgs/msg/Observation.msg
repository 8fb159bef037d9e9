# What the robot reported at one control tick (topic /telemoma/observation).
Header header                 # stamp: wall time of the tick
uint64 tick                   # the tick of the Action it pairs with
ArmState[] arms
float64[3] base_pose          # x (m), y (m), yaw (rad) since the session's reset (odometry)
float64[3] base_velocity      # vx, vy (m/s), wz (rad/s)
bool has_torso
float64 torso                 # m
bool has_head
float64 head_pan              # rad
float64 head_tilt             # rad
string[] joint_names          # newest joint state when the tick ran
float64[] joint_positions
float64[] joint_velocities
