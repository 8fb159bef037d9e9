<?xml version="1.0"?>
<!-- The demo on an existing ROS master: the fake-controller simulator plus teleop driven by the
     bundled recorded VR session (configs/demo_vr.yaml).
     roslaunch telemoma demo.launch robot:=tiago [rviz:=true] [rate:=50]
     (`telemoma demo` does the same with its own private roscore, and prints a summary.)
     When the recording has been replayed to its end, teleop says so and the robot holds. -->
<launch>
  <arg name="robot" default="tiago" doc="tiago, hsr or fetch"/>
  <arg name="config" default="demo_vr" doc="a config whose device replays a recording (source: bag)"/>
  <arg name="rate" default="" doc="control rate in Hz; empty: the config's rate_hz"/>
  <arg name="profile" default="" doc="robot profile name or YAML path; empty: the robot's"/>
  <arg name="rviz" default="false" doc="also start RViz with launch/telemoma.rviz"/>
  <arg name="camera" default="$(arg rviz)" doc="the simulator's synthetic head camera (on with rviz)"/>
  <arg name="args" default="" doc="extra telemoma options for teleop, e.g. -v"/>

  <include file="$(find telemoma)/launch/sim.launch">
    <arg name="robot" value="$(arg robot)"/>
    <arg name="camera" value="$(arg camera)"/>
  </include>
  <include file="$(find telemoma)/launch/teleop.launch">
    <arg name="robot" value="$(arg robot)"/>
    <arg name="config" value="$(arg config)"/>
    <arg name="rate" value="$(arg rate)"/>
    <arg name="profile" value="$(arg profile)"/>
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="args" value="$(arg args)"/>
  </include>
</launch>
