# Desired, actual and error state of a joint trajectory controller (control_msgs 1.5).
Header header
string[] joint_names
trajectory_msgs/JointTrajectoryPoint desired
trajectory_msgs/JointTrajectoryPoint actual
trajectory_msgs/JointTrajectoryPoint error  # desired - actual
