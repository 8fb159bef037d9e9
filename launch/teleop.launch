<?xml version="1.0"?>
<!-- The teleop node: devices + teleoperation channel + robot interface in one process.
     roslaunch telemoma teleop.launch robot:=tiago config:=only_vr
     On two machines (robot PC runs the controllers, operator PC runs this), see launch/README.md. -->
<launch>
  <arg name="robot" default="tiago" doc="tiago, hsr or fetch"/>
  <arg name="config" default="only_vr" doc="device assignment: a name in configs/ or a YAML path"/>
  <arg name="rate" default="100" doc="control rate in Hz"/>
  <arg name="machine" default="" doc="a machine declared with a machine tag in an including launch file; empty: local"/>
  <arg name="args" default="" doc="extra telemoma options, e.g. -v"/>

  <node if="$(eval machine == '')" name="telemoma_teleop" pkg="telemoma" type="telemoma_node"
        args="$(arg args) teleop --robot $(arg robot) --config $(arg config) --rate $(arg rate)"
        output="screen" required="true"/>
  <node unless="$(eval machine == '')" machine="$(arg machine)" name="telemoma_teleop" pkg="telemoma"
        type="telemoma_node" args="$(arg args) teleop --robot $(arg robot) --config $(arg config) --rate $(arg rate)"
        output="screen" required="true"/>
</launch>
