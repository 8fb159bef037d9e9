<?xml version="1.0"?>
<!-- The teleop node: devices + teleoperation channel + robot interface in one process.
     roslaunch telemoma teleop.launch robot:=tiago config:=only_vr [rate:=50] [profile:=my_tiago]
     The node reads its private parameters (~robot, ~config, ~rate, ~profile, ~devices/NAME/KEY); the
     YAML files (configs/CONFIG.yaml, configs/robots/ROBOT.yaml) are the defaults. An argument left
     empty sets no parameter, so the config's own rate_hz and the robot's profile stay in force.
     Keyboard configs need a terminal: launch_prefix:="xterm -e" opens one for the node.
     On two machines (robot PC runs the controllers, operator PC runs this), see launch/README.md. -->
<launch>
  <arg name="robot" default="tiago" doc="tiago, hsr or fetch"/>
  <arg name="config" default="only_vr" doc="device assignment: a name in configs/ or a YAML path"/>
  <arg name="rate" default="" doc="control rate in Hz; empty: the config's rate_hz (100 if it has none)"/>
  <arg name="profile" default="" doc="robot profile name in configs/robots/ or YAML path; empty: the robot's"/>
  <arg name="launch_prefix" default="" doc="e.g. 'xterm -e' for keyboard configs (they need a terminal)"/>
  <arg name="rviz" default="false" doc="also start RViz with launch/telemoma.rviz"/>
  <arg name="machine" default="" doc="a machine declared with a machine tag in an including launch file; empty: local"/>
  <arg name="args" default="" doc="extra telemoma options, e.g. -v"/>

  <group if="$(eval machine == '')">
    <node name="telemoma_teleop" pkg="telemoma" type="telemoma_node" args="$(arg args) teleop"
          launch-prefix="$(arg launch_prefix)" output="screen" required="true">
      <param name="robot" value="$(arg robot)"/>
      <param name="config" value="$(arg config)"/>
      <param if="$(eval rate != '')" name="rate" value="$(arg rate)" type="double"/>
      <param if="$(eval profile != '')" name="profile" value="$(arg profile)"/>
    </node>
  </group>
  <group unless="$(eval machine == '')">
    <node machine="$(arg machine)" name="telemoma_teleop" pkg="telemoma" type="telemoma_node"
          args="$(arg args) teleop" launch-prefix="$(arg launch_prefix)" output="screen" required="true">
      <param name="robot" value="$(arg robot)"/>
      <param name="config" value="$(arg config)"/>
      <param if="$(eval rate != '')" name="rate" value="$(arg rate)" type="double"/>
      <param if="$(eval profile != '')" name="profile" value="$(arg profile)"/>
    </node>
  </group>

  <include if="$(arg rviz)" file="$(find telemoma)/launch/rviz.launch">
    <arg name="robot" value="$(arg robot)"/>
  </include>
</launch>
