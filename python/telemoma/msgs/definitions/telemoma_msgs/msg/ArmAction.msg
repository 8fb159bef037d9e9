# One arm's share of a consolidated tick (telemoma.channel.schema.ArmAction).
string side            # "left" | "right" (the channel slot)
string mode            # "hold" | "delta" | "pose" | "joints"
string frame           # the arm's base frame (the frame of delta and pose)
float64[6] delta       # dx, dy, dz (m), rotation vector (rad) in frame; zero unless mode == "delta"
float64[7] pose        # x, y, z (m), qx, qy, qz, qw in frame; zeros unless mode == "pose"
float64[] joints       # joint targets (rad / m) when mode == "joints"
bool engaged           # the operator's deadman for this arm
bool reanchor          # engaged rose this tick: the target restarted from the measured pose
bool clamped           # the delta was cut to the per-tick step limit
bool has_gripper       # false: this tick keeps the gripper where it is
float64 gripper        # commanded opening in [0, 1] (1 = open) when has_gripper
string source          # device that produced the arm command
