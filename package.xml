<?xml version="1.0"?>
<package format="3">
  <name>telemoma</name>
  <version>0.1.0</version>
  <description>Modular whole-body teleoperation for mobile manipulators (Tiago++, HSR, Fetch): devices,
    teleoperation channel, robot interfaces, fake-controller simulator.</description>
  <maintainer email="telemoma@example.org">TeleMoMa developers</maintainer>
  <license>MIT</license>
  <!-- A catkin package (catkin_make / catkin build in a workspace, README "On the robot PC"); the same
       CMakeLists.txt also builds the Python wheel with scikit-build-core (scripts/setup.sh). -->
  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend condition="$ROS_PYTHON_VERSION == 3">python3-setuptools</buildtool_depend>
  <build_depend>pybind11-dev</build_depend>
  <build_depend>eigen</build_depend>
  <build_depend>orocos_kdl</build_depend>
  <build_depend>urdfdom</build_depend>
  <build_depend>urdfdom_headers</build_depend>
  <build_depend>libconsole-bridge-dev</build_depend>
  <exec_depend>orocos_kdl</exec_depend>
  <exec_depend>urdfdom</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>actionlib_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>control_msgs</exec_depend>
  <exec_depend>topic_tools</exec_depend>
</package>
