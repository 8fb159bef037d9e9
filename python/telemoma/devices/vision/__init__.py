"""Vision interface: whole-body teleoperation from one RGB-D camera watching the operator.

camera sources -> MediaPipe holistic (tracker) -> 3-D keypoints from depth (depth) -> body quantities
(body) -> smoothing (filters) -> reference capture (reference) -> channel commands (mapping).
The device (device.VisionDevice) runs that chain live or from a recorded keypoint stream (rawmsg).
Modules import MediaPipe, OpenCV and rospy only where they need them.
"""
