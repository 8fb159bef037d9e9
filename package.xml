<?xml version="1.0"?>
<package format="2">
  <name>telemoma</name>
  <version>0.1.0</version>
  <description>Modular whole-body teleoperation for mobile manipulators (Tiago++, HSR, Fetch): devices,
    teleoperation channel, robot interfaces, fake-controller simulator.</description>
  <maintainer email="telemoma@example.org">TeleMoMa developers</maintainer>
  <license>MIT</license>
  <!-- Built by scripts/setup.sh (scikit-build-core into .venv), not by catkin: this manifest lets
       `roslaunch telemoma <file>.launch` find launch/ once the checkout is on ROS_PACKAGE_PATH. -->
  <buildtool_depend>cmake</buildtool_depend>
  <depend>rospy</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>trajectory_msgs</depend>
  <depend>actionlib</depend>
  <depend>tf2_msgs</depend>
  <depend>orocos_kdl</depend>
  <depend>urdfdom</depend>
  <export>
    <build_type>cmake</build_type>
  </export>
</package>
