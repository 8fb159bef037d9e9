<?xml version="1.0"?>
<!-- RViz with launch/telemoma.rviz: the robot model, tf, the commanded end-effector targets
     (/telemoma/ee_targets, published by teleop) and the head camera (sim.launch camera:=true).
     The config names one camera topic, /telemoma/rviz/camera, remapped here to the robot's. -->
<launch>
  <arg name="robot" default="tiago" doc="tiago, hsr or fetch (picks the camera topic)"/>
  <arg name="camera_topic" default="$(eval {'tiago': '/xtion/rgb/image_raw', 'hsr': '/hsrb/head_rgbd_sensor/rgb/image_raw', 'fetch': '/head_camera/rgb/image_raw'}[robot])"/>
  <node name="telemoma_rviz" pkg="rviz" type="rviz" args="-d $(find telemoma)/launch/telemoma.rviz">
    <remap from="/telemoma/rviz/camera" to="$(arg camera_topic)"/>
  </node>
</launch>
