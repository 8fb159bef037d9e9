<?xml version="1.0"?>
<!-- TeleMoMa kinematic model of the Toyota HSR-B (hsrb4s). Written for this project from the joint
     facts of hsr-project/hsrb_description (robots/hsrb4s.urdf): names, origins, axes, limits, the
     torso/arm_lift coupling (mimic x0.5) and the zero-range wrist F/T frame joint. As upstream, there are
     no base joints: whole-body IK adds a virtual planar base (x, y, yaw) in code. Primitive geometry. -->
<robot name="hsrb">
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <link name="base_footprint"/>
  <joint name="base_footprint_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="base_link">
    <visual><origin xyz="0 0 0.15" rpy="0 0 0"/><geometry><cylinder radius="0.215" length="0.3"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.15" rpy="0 0 0"/><geometry><cylinder radius="0.215" length="0.3"/></geometry></collision>
    <inertial><origin xyz="0 0 0.15"/><mass value="50"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="base_range_sensor_joint" type="fixed">
    <parent link="base_link"/>
    <child link="base_range_sensor_link"/>
    <origin xyz="0.1675 0.0 0.1844" rpy="0 0 0"/>
  </joint>
  <link name="base_range_sensor_link"/>
  <joint name="base_imu_frame_joint" type="fixed">
    <parent link="base_link"/>
    <child link="base_imu_frame"/>
    <origin xyz="0.0005 0.1296 0.181" rpy="0 0 0"/>
  </joint>
  <link name="base_imu_frame"/>
  <joint name="torso_lift_joint" type="prismatic">
    <parent link="base_link"/>
    <child link="torso_lift_link"/>
    <origin xyz="0 0 0.752" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.345" effort="300.0" velocity="0.1"/>
    <mimic joint="arm_lift_joint" multiplier="0.5" offset="0"/>
  </joint>
  <link name="torso_lift_link">
    <visual><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="0.1 0.15 0.2"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="0.1 0.15 0.2"/></geometry></collision>
    <inertial><origin xyz="0 0 -0.1"/><mass value="3"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="head_pan_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="head_pan_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.84" upper="1.75" effort="100.0" velocity="1.0"/>
  </joint>
  <link name="head_pan_link">
    <visual><origin xyz="0 0 0.03" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.05"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.03" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.05"/></geometry></collision>
    <inertial><origin xyz="0 0 0.03"/><mass value="0.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="head_tilt_joint" type="revolute">
    <parent link="head_pan_link"/>
    <child link="head_tilt_link"/>
    <origin xyz="0.02 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.57" upper="0.52" effort="100.0" velocity="1.0"/>
  </joint>
  <link name="head_tilt_link">
    <visual><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><box size="0.12 0.2 0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><box size="0.12 0.2 0.1"/></geometry></collision>
    <inertial><origin xyz="0 0 0.1"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="head_rgbd_sensor_joint" type="fixed">
    <parent link="head_tilt_link"/>
    <child link="head_rgbd_sensor_link"/>
    <origin xyz="-0.079796 0.022 0.215172" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
  <link name="head_rgbd_sensor_link"/>
  <joint name="head_center_camera_frame_joint" type="fixed">
    <parent link="head_tilt_link"/>
    <child link="head_center_camera_frame"/>
    <origin xyz="0.0195 0 0.061" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
  <link name="head_center_camera_frame"/>
  <joint name="arm_lift_joint" type="prismatic">
    <parent link="base_link"/>
    <child link="arm_lift_link"/>
    <origin xyz="0 0 0.34" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.69" effort="300.0" velocity="0.2"/>
  </joint>
  <link name="arm_lift_link">
    <visual><origin xyz="0.08 0.04 0" rpy="0 0 0"/><geometry><box size="0.1 0.1 0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.08 0.04 0" rpy="0 0 0"/><geometry><box size="0.1 0.1 0.1"/></geometry></collision>
    <inertial><origin xyz="0.08 0.04 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="arm_flex_joint" type="revolute">
    <parent link="arm_lift_link"/>
    <child link="arm_flex_link"/>
    <origin xyz="0.141 0.078 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.62" upper="0.0" effort="100.0" velocity="1.2"/>
  </joint>
  <link name="arm_flex_link">
    <visual><origin xyz="0 0 0.17" rpy="0 0 0"/><geometry><box size="0.08 0.08 0.345"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.17" rpy="0 0 0"/><geometry><box size="0.08 0.08 0.345"/></geometry></collision>
    <inertial><origin xyz="0 0 0.17"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="arm_roll_joint" type="revolute">
    <parent link="arm_flex_link"/>
    <child link="arm_roll_link"/>
    <origin xyz="0.005 0 0.345" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09" upper="3.84" effort="100.0" velocity="2.0"/>
  </joint>
  <link name="arm_roll_link">
    <visual><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.1"/></geometry></collision>
    <inertial><origin xyz="0 0 -0.05"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="wrist_flex_joint" type="revolute">
    <parent link="arm_roll_link"/>
    <child link="wrist_flex_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.92" upper="1.22" effort="100.0" velocity="1.5"/>
  </joint>
  <link name="wrist_flex_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.035" length="0.06"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.035" length="0.06"/></geometry></collision>
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="wrist_roll_joint" type="revolute">
    <parent link="wrist_flex_link"/>
    <child link="wrist_ft_sensor_mount_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.92" upper="3.67" effort="100.0" velocity="1.5"/>
  </joint>
  <link name="wrist_ft_sensor_mount_link">
    <visual><origin xyz="0 0 0.035" rpy="0 0 0"/><geometry><cylinder radius="0.035" length="0.07"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.035" rpy="0 0 0"/><geometry><cylinder radius="0.035" length="0.07"/></geometry></collision>
    <inertial><origin xyz="0 0 0.035"/><mass value="0.3"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <!-- zero-range revolute joint (lower = upper = 0), as upstream: a URDF reader must treat it as fixed -->
  <joint name="wrist_ft_sensor_frame_joint" type="revolute">
    <parent link="wrist_ft_sensor_mount_link"/>
    <child link="wrist_ft_sensor_frame"/>
    <origin xyz="0 0 0.0735" rpy="3.141592653589793 0 0"/>
    <limit lower="0" upper="0" effort="100.0" velocity="1.5"/>
  </joint>
  <link name="wrist_ft_sensor_frame"/>
  <joint name="wrist_ft_sensor_frame_inverse_joint" type="fixed">
    <parent link="wrist_ft_sensor_frame"/>
    <child link="wrist_roll_link"/>
    <origin xyz="0 0 0.0735" rpy="-3.141592653589793 0 0"/>
  </joint>
  <link name="wrist_roll_link">
    <visual><origin xyz="0 0 0.015" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.03"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.015" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.03"/></geometry></collision>
    <inertial><origin xyz="0 0 0.015"/><mass value="0.3"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="hand_palm_joint" type="fixed">
    <parent link="wrist_roll_link"/>
    <child link="hand_palm_link"/>
    <origin xyz="0.012 0 0.1405" rpy="0 0 3.141592653589793"/>
  </joint>
  <link name="hand_palm_link">
    <visual><origin xyz="0 0 -0.03" rpy="0 0 0"/><geometry><box size="0.06 0.1 0.05"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 -0.03" rpy="0 0 0"/><geometry><box size="0.06 0.1 0.05"/></geometry></collision>
    <inertial><origin xyz="0 0 -0.03"/><mass value="0.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="hand_camera_frame_joint" type="fixed">
    <parent link="hand_palm_link"/>
    <child link="hand_camera_frame"/>
    <origin xyz="0.039 0 -0.0045" rpy="0 0 0"/>
  </joint>
  <link name="hand_camera_frame"/>
  <joint name="hand_motor_joint" type="revolute">
    <parent link="hand_palm_link"/>
    <child link="hand_motor_dummy_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.798" upper="1.24" effort="100.0" velocity="1.0"/>
  </joint>
  <link name="hand_motor_dummy_link"/>
  <joint name="hand_l_proximal_joint" type="revolute">
    <parent link="hand_palm_link"/>
    <child link="hand_l_proximal_link"/>
    <origin xyz="-0.01675 -0.0245 -0.0175" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.798" upper="1.24" effort="100.0" velocity="1.0"/>
    <mimic joint="hand_motor_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="hand_l_proximal_link">
    <visual><origin xyz="0 0 0.035" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.07"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.035" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.07"/></geometry></collision>
    <inertial><origin xyz="0 0 0.035"/><mass value="0.05"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="hand_r_proximal_joint" type="revolute">
    <parent link="hand_palm_link"/>
    <child link="hand_r_proximal_link"/>
    <origin xyz="-0.01675 0.0245 -0.0175" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.798" upper="1.24" effort="100.0" velocity="1.0"/>
    <mimic joint="hand_motor_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="hand_r_proximal_link">
    <visual><origin xyz="0 0 0.035" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.07"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.035" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.07"/></geometry></collision>
    <inertial><origin xyz="0 0 0.035"/><mass value="0.05"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
</robot>
