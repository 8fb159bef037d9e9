# One body part of the teleoperated robot, as the teleop node's channel saw it on the latest tick.
string part          # left_arm, right_arm, left_gripper, right_gripper, base, torso, head
string owner         # the device the configuration assigns to this part ("" = none)
string source        # the device whose command the robot got this tick ("" = none: holding/stopped)
bool engaged         # arms: the operator's deadman is held and the arm follows; other parts: commanded
bool stale           # the owner's stream went silent: the part fell back (base stopped, arm holds)
bool clamped         # arms: this tick's step was cut to the per-tick limit (operator ahead of the robot)
float32 silent_s     # seconds since the owner's last sample reached the robot (-1 = never)
