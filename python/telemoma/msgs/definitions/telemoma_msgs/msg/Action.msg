# The consolidated action of one control tick (topic /telemoma/action).
# Units SI; arm deltas/poses in each arm's base frame, base twist in base_footprint (REP-103/105).
Header header          # stamp: wall time of the tick
uint64 tick            # control-loop tick counter within the session
ArmAction[] arms       # one per arm slot the robot has
float64[3] base        # vx (m/s), vy (m/s), wz (rad/s)
float64 torso_delta    # m this tick
bool has_torso_height
float64 torso_height   # absolute torso target (m) when has_torso_height
bool has_head
bool head_relative     # true: pan/tilt are changes this tick; false: absolute angles
float64 head_pan       # rad
float64 head_tilt      # rad
bool estopped          # the e-stop latch is set: everything holds, base zero
string[] stale         # parts that fell back this tick because their stream went silent
string[] source_parts  # part names, parallel to source_devices
string[] source_devices
