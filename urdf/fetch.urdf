<?xml version="1.0"?>
<!-- TeleMoMa kinematic model of the Fetch mobile manipulator. Written for this project from
     the joint facts of fetch_description (ZebraDevs/fetch_ros@ros1, robots/fetch.urdf): joint names,
     origins, axes and limits; geometry is simple primitives, no meshes. -->
<robot name="fetch">
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <!-- dummy root link without inertia above base_link (KDL-style readers need an inertia-free root) -->
  <link name="fetch_root"/>
  <joint name="fetch_root_joint" type="fixed">
    <parent link="fetch_root"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="base_link">
    <visual><origin xyz="0 0 0.18" rpy="0 0 0"/><geometry><cylinder radius="0.28" length="0.35"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.18" rpy="0 0 0"/><geometry><cylinder radius="0.28" length="0.35"/></geometry></collision>
    <inertial><origin xyz="0 0 0.18"/><mass value="70"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="r_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="r_wheel_link"/>
    <origin xyz="0.0012914 -0.18738 0.055325" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="8.85" velocity="17.4"/>
  </joint>
  <link name="r_wheel_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.0613" length="0.05"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.0613" length="0.05"/></geometry></collision>
    <inertial><origin xyz="0 0 0"/><mass value="4"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="l_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="l_wheel_link"/>
    <origin xyz="0.0012914 0.18738 0.055325" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="8.85" velocity="17.4"/>
  </joint>
  <link name="l_wheel_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.0613" length="0.05"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.0613" length="0.05"/></geometry></collision>
    <inertial><origin xyz="0 0 0"/><mass value="4"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="laser_joint" type="fixed">
    <parent link="base_link"/>
    <child link="laser_link"/>
    <origin xyz="0.235 0 0.2878" rpy="3.141592653589793 0 0"/>
  </joint>
  <link name="laser_link"/>
  <joint name="estop_joint" type="fixed">
    <parent link="base_link"/>
    <child link="estop_link"/>
    <origin xyz="-0.12465 0.23892 0.31127" rpy="1.5708 0 0"/>
  </joint>
  <link name="estop_link"/>
  <joint name="torso_fixed_joint" type="fixed">
    <parent link="base_link"/>
    <child link="torso_fixed_link"/>
    <origin xyz="-0.086875 0 0.377425" rpy="0 0 0"/>
  </joint>
  <link name="torso_fixed_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.3 0.3 0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.3 0.3 0.1"/></geometry></collision>
  </link>
  <joint name="torso_lift_joint" type="prismatic">
    <parent link="base_link"/>
    <child link="torso_lift_link"/>
    <origin xyz="-0.086875 0 0.37743" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.38615" effort="450.0" velocity="0.1"/>
  </joint>
  <link name="torso_lift_link">
    <visual><origin xyz="0 0 0.3" rpy="0 0 0"/><geometry><box size="0.2 0.3 0.8"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.3" rpy="0 0 0"/><geometry><box size="0.2 0.3 0.8"/></geometry></collision>
    <inertial><origin xyz="0 0 0.3"/><mass value="10"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="bellows_joint" type="prismatic">
    <parent link="torso_lift_link"/>
    <child link="bellows_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.4" effort="5.0" velocity="0.1"/>
    <mimic joint="torso_lift_joint" multiplier="0.5" offset="0"/>
  </joint>
  <link name="bellows_link"/>
  <joint name="head_pan_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="head_pan_link"/>
    <origin xyz="0.053125 0 0.603001417713939" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.57" upper="1.57" effort="0.32" velocity="1.57"/>
  </joint>
  <link name="head_pan_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.15 0.15 0.05"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.15 0.15 0.05"/></geometry></collision>
    <inertial><origin xyz="0 0 0"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="head_tilt_joint" type="revolute">
    <parent link="head_pan_link"/>
    <child link="head_tilt_link"/>
    <origin xyz="0.14253 0 0.057999" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.76" upper="1.45" effort="0.68" velocity="1.57"/>
  </joint>
  <link name="head_tilt_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.08 0.25 0.08"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.08 0.25 0.08"/></geometry></collision>
    <inertial><origin xyz="0 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="head_camera_joint" type="fixed">
    <parent link="head_tilt_link"/>
    <child link="head_camera_link"/>
    <origin xyz="0.055 0 0.0225" rpy="0 0 0"/>
  </joint>
  <link name="head_camera_link"/>
  <joint name="head_camera_rgb_joint" type="fixed">
    <parent link="head_camera_link"/>
    <child link="head_camera_rgb_frame"/>
    <origin xyz="0 0.02 0" rpy="0 0 0"/>
  </joint>
  <link name="head_camera_rgb_frame"/>
  <joint name="head_camera_rgb_optical_joint" type="fixed">
    <parent link="head_camera_rgb_frame"/>
    <child link="head_camera_rgb_optical_frame"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
  <link name="head_camera_rgb_optical_frame"/>
  <joint name="head_camera_depth_joint" type="fixed">
    <parent link="head_camera_link"/>
    <child link="head_camera_depth_frame"/>
    <origin xyz="0 0.045 0" rpy="0 0 0"/>
  </joint>
  <link name="head_camera_depth_frame"/>
  <joint name="head_camera_depth_optical_joint" type="fixed">
    <parent link="head_camera_depth_frame"/>
    <child link="head_camera_depth_optical_frame"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
  <link name="head_camera_depth_optical_frame"/>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="shoulder_pan_link"/>
    <origin xyz="0.119525 0 0.34858" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6056" upper="1.6056" effort="33.82" velocity="1.256"/>
  </joint>
  <link name="shoulder_pan_link">
    <visual><origin xyz="0.06 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.12"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.06 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.12"/></geometry></collision>
    <inertial><origin xyz="0.06 0 0"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_pan_link"/>
    <child link="shoulder_lift_link"/>
    <origin xyz="0.117 0 0.06" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.221" upper="1.518" effort="131.76" velocity="1.454"/>
  </joint>
  <link name="shoulder_lift_link">
    <visual><origin xyz="0.06 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.12"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.06 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.12"/></geometry></collision>
    <inertial><origin xyz="0.06 0 0"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="upperarm_roll_joint" type="continuous">
    <parent link="shoulder_lift_link"/>
    <child link="upperarm_roll_link"/>
    <origin xyz="0.219 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="76.94" velocity="1.571"/>
  </joint>
  <link name="upperarm_roll_link">
    <visual><origin xyz="0.06 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.12"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.06 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.12"/></geometry></collision>
    <inertial><origin xyz="0.06 0 0"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="elbow_flex_joint" type="revolute">
    <parent link="upperarm_roll_link"/>
    <child link="elbow_flex_link"/>
    <origin xyz="0.133 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.251" upper="2.251" effort="66.18" velocity="1.521"/>
  </joint>
  <link name="elbow_flex_link">
    <visual><origin xyz="0.06 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.12"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.06 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.12"/></geometry></collision>
    <inertial><origin xyz="0.06 0 0"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="forearm_roll_joint" type="continuous">
    <parent link="elbow_flex_link"/>
    <child link="forearm_roll_link"/>
    <origin xyz="0.197 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="29.35" velocity="1.571"/>
  </joint>
  <link name="forearm_roll_link">
    <visual><origin xyz="0.06 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.12"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.06 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.12"/></geometry></collision>
    <inertial><origin xyz="0.06 0 0"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="wrist_flex_joint" type="revolute">
    <parent link="forearm_roll_link"/>
    <child link="wrist_flex_link"/>
    <origin xyz="0.1245 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.16" upper="2.16" effort="25.7" velocity="2.268"/>
  </joint>
  <link name="wrist_flex_link">
    <visual><origin xyz="0.06 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.12"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.06 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.12"/></geometry></collision>
    <inertial><origin xyz="0.06 0 0"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="wrist_roll_joint" type="continuous">
    <parent link="wrist_flex_link"/>
    <child link="wrist_roll_link"/>
    <origin xyz="0.1385 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="7.36" velocity="2.268"/>
  </joint>
  <link name="wrist_roll_link">
    <visual><origin xyz="0.06 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.12"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.06 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.12"/></geometry></collision>
    <inertial><origin xyz="0.06 0 0"/><mass value="2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="gripper_axis" type="fixed">
    <parent link="wrist_roll_link"/>
    <child link="gripper_link"/>
    <origin xyz="0.16645 0 0" rpy="0 0 0"/>
  </joint>
  <link name="gripper_link">
    <visual><origin xyz="-0.07 0 0" rpy="0 0 0"/><geometry><box size="0.07 0.12 0.06"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="-0.07 0 0" rpy="0 0 0"/><geometry><box size="0.07 0.12 0.06"/></geometry></collision>
    <inertial><origin xyz="-0.07 0 0"/><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="r_gripper_finger_joint" type="prismatic">
    <parent link="gripper_link"/>
    <child link="r_gripper_finger_link"/>
    <origin xyz="0 0.015425 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.05" effort="60" velocity="0.05"/>
  </joint>
  <link name="r_gripper_finger_link">
    <visual><origin xyz="0 0.0075 0" rpy="0 0 0"/><geometry><box size="0.06 0.015 0.03"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0.0075 0" rpy="0 0 0"/><geometry><box size="0.06 0.015 0.03"/></geometry></collision>
    <inertial><origin xyz="0 0.0075 0"/><mass value="0.1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="l_gripper_finger_joint" type="prismatic">
    <parent link="gripper_link"/>
    <child link="l_gripper_finger_link"/>
    <origin xyz="0 -0.015425 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.05" effort="60" velocity="0.05"/>
  </joint>
  <link name="l_gripper_finger_link">
    <visual><origin xyz="0 -0.0075 0" rpy="0 0 0"/><geometry><box size="0.06 0.015 0.03"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 -0.0075 0" rpy="0 0 0"/><geometry><box size="0.06 0.015 0.03"/></geometry></collision>
    <inertial><origin xyz="0 -0.0075 0"/><mass value="0.1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
</robot>
