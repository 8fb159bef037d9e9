"""The teleop node's ROS face: parameters, status topic and diagnostics, e-stop/reset services,
end-effector markers, the operator status line, and start/end warnings for conditions.

Modules import rospy only inside functions, so the robot and channel code can use `conditions`
without a ROS installation.
"""
