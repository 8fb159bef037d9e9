<?xml version="1.0"?>
<!-- The demo on an existing ROS master: the fake-controller simulator plus teleop driven by the
     bundled recorded VR session (configs/demo_vr.yaml).
     roslaunch telemoma demo.launch robot:=tiago
     (`telemoma demo` does the same with its own private roscore, and prints a summary.) -->
<launch>
  <arg name="robot" default="tiago" doc="tiago, hsr or fetch"/>
  <arg name="config" default="demo_vr" doc="a config whose device replays a recording (source: bag)"/>

  <include file="$(find telemoma)/launch/sim.launch">
    <arg name="robot" value="$(arg robot)"/>
  </include>
  <include file="$(find telemoma)/launch/teleop.launch">
    <arg name="robot" value="$(arg robot)"/>
    <arg name="config" value="$(arg config)"/>
  </include>
</launch>
