# One arm's measured state (telemoma.channel.schema.ArmState).
string side
string frame                  # the arm's base frame
geometry_msgs/Pose pose       # end-effector pose in frame
float64 gripper               # opening in [0, 1] (1 = open)
