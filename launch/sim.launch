<?xml version="1.0"?>
<!-- The fake-controller simulator: one node exposing the robot's real controller topics and actions.
     roslaunch telemoma sim.launch robot:=tiago [camera:=true]
     What it exposes per robot is listed in python/telemoma/sim/robots/<robot>.yaml and logged at start. -->
<launch>
  <arg name="robot" default="tiago" doc="tiago, hsr or fetch"/>
  <arg name="camera" default="false" doc="also publish a synthetic head-camera stream"/>
  <arg name="config" default="" doc="a sim config YAML instead of the bundled one for the robot"/>
  <arg name="args" default="" doc="extra telemoma options, e.g. -v"/>

  <arg name="_camera" value="$(eval '--camera' if camera else '')"/>
  <arg name="_config" value="$(eval ('--config ' + config) if config else '')"/>
  <node name="telemoma_sim" pkg="telemoma" type="telemoma_node"
        args="$(arg args) sim --robot $(arg robot) $(arg _camera) $(arg _config)"
        output="screen" required="true"/>
</launch>
