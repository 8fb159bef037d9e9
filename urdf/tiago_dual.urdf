<?xml version="1.0"?>
<!-- TeleMoMa kinematic model of PAL Tiago++ (tiago_dual, omni base, Robotiq 2F-85 style grippers).
     Written for this project from the joint facts of pal-robotics/tiago_dual_robot and tiago_robot
     (kinetic-devel): names, origins, axes and limits. The right wrist carries the F/T sensor frames as on
     TeleMoMa's robot. Primitive geometry only, no meshes. Soft limits (<safety_controller>) as in PAL's description: the
     limits PAL's controllers enforce, 0.07 rad inside <limit> on arm joints 1-4 and the head, 0.02 rad on 5-7. -->
<robot name="tiago_dual">
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <link name="base_footprint"/>
  <joint name="base_footprint_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.0762" rpy="0 0 0"/>
  </joint>
  <link name="base_link">
    <visual><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><box size="0.6 0.5 0.25"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><box size="0.6 0.5 0.25"/></geometry></collision>
    <inertial><origin xyz="0 0 0.05"/><mass value="40"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="torso_fixed_joint" type="fixed">
    <parent link="base_link"/>
    <child link="torso_fixed_link"/>
    <origin xyz="-0.062 0 0.193" rpy="0 0 0"/>
  </joint>
  <link name="torso_fixed_link">
    <visual><origin xyz="0 0 0.3" rpy="0 0 0"/><geometry><box size="0.23 0.3 0.6"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.3" rpy="0 0 0"/><geometry><box size="0.23 0.3 0.6"/></geometry></collision>
    <inertial><origin xyz="0 0 0.3"/><mass value="10"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="torso_lift_joint" type="prismatic">
    <parent link="torso_fixed_link"/>
    <child link="torso_lift_link"/>
    <origin xyz="0 0 0.597" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.35" effort="2000" velocity="0.07"/>
    <safety_controller k_position="20" k_velocity="20" soft_lower_limit="0.0" soft_upper_limit="0.35"/>
  </joint>
  <link name="torso_lift_link">
    <visual><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="0.25 0.4 0.3"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="0.25 0.4 0.3"/></geometry></collision>
    <inertial><origin xyz="0 0 -0.1"/><mass value="8"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="head_1_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="head_1_link"/>
    <origin xyz="0.182 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.3089969389957472" upper="1.3089969389957472" effort="5.197" velocity="3.0"/>
    <safety_controller k_position="20" k_velocity="20" soft_lower_limit="-1.2389969389957471" soft_upper_limit="1.2389969389957471"/>
  </joint>
  <link name="head_1_link">
    <visual><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry></collision>
    <inertial><origin xyz="0 0 0.05"/><mass value="0.6"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="head_2_joint" type="revolute">
    <parent link="head_1_link"/>
    <child link="head_2_link"/>
    <origin xyz="0.005 0 0.098" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="0.7853981633974483" effort="2.77" velocity="3.0"/>
    <safety_controller k_position="20" k_velocity="20" soft_lower_limit="-0.9771975511965976" soft_upper_limit="0.7153981633974482"/>
  </joint>
  <link name="head_2_link">
    <visual><origin xyz="0.05 0.08 0" rpy="0 0 0"/><geometry><box size="0.15 0.2 0.2"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.05 0.08 0" rpy="0 0 0"/><geometry><box size="0.15 0.2 0.2"/></geometry></collision>
    <inertial><origin xyz="0.05 0.08 0"/><mass value="0.6"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="xtion_joint" type="fixed">
    <parent link="head_2_link"/>
    <child link="xtion_link"/>
    <origin xyz="0.0908 0.08 0" rpy="-1.57012 0 0"/>
  </joint>
  <link name="xtion_link"/>
  <joint name="xtion_optical_joint" type="fixed">
    <parent link="xtion_link"/>
    <child link="xtion_optical_frame"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
  <link name="xtion_optical_frame"/>
  <joint name="xtion_orbbec_aux_joint" type="fixed">
    <parent link="xtion_link"/>
    <child link="xtion_orbbec_aux_joint_frame"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="xtion_orbbec_aux_joint_frame"/>
  <joint name="xtion_rgb_joint" type="fixed">
    <parent link="xtion_orbbec_aux_joint_frame"/>
    <child link="xtion_rgb_frame"/>
    <origin xyz="0 0.022 0" rpy="0 0 0"/>
  </joint>
  <link name="xtion_rgb_frame"/>
  <joint name="xtion_rgb_optical_joint" type="fixed">
    <parent link="xtion_rgb_frame"/>
    <child link="xtion_rgb_optical_frame"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
  <link name="xtion_rgb_optical_frame"/>
  <joint name="xtion_depth_joint" type="fixed">
    <parent link="xtion_rgb_frame"/>
    <child link="xtion_depth_frame"/>
    <origin xyz="0.004129187047703632 0.04725940062611895 0.0009964130872557092" rpy="0.00010486290630307465 0.025879791315851476 -0.014443501072220134"/>
  </joint>
  <link name="xtion_depth_frame"/>
  <joint name="xtion_depth_optical_joint" type="fixed">
    <parent link="xtion_depth_frame"/>
    <child link="xtion_depth_optical_frame"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
  <link name="xtion_depth_optical_frame"/>
  <joint name="arm_left_1_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="arm_left_1_link"/>
    <origin xyz="0.02556 0.19 -0.171" rpy="3.141592653589793 0 1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.1780972450961724" upper="1.5707963267948966" effort="43.0" velocity="1.95"/>
    <safety_controller k_position="20" k_velocity="20" soft_lower_limit="-1.1080972450961724" soft_upper_limit="1.5007963267948965"/>
  </joint>
  <link name="arm_left_1_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry></collision>
    <inertial><origin xyz="0 0 0"/><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="arm_left_2_joint" type="revolute">
    <parent link="arm_left_1_link"/>
    <child link="arm_left_2_link"/>
    <origin xyz="0.125 -0.0195 0.031" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.1780972450961724" upper="1.5707963267948966" effort="43.0" velocity="1.95"/>
    <safety_controller k_position="20" k_velocity="20" soft_lower_limit="-1.1080972450961724" soft_upper_limit="1.5007963267948965"/>
  </joint>
  <link name="arm_left_2_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry></collision>
    <inertial><origin xyz="0 0 0"/><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="arm_left_3_joint" type="revolute">
    <parent link="arm_left_2_link"/>
    <child link="arm_left_3_link"/>
    <origin xyz="0.0895 0 -0.0015" rpy="-1.5707963267948966 3.141592653589793 -1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7853981633974483" upper="3.9269908169872414" effort="26" velocity="2.35"/>
    <safety_controller k_position="20" k_velocity="20" soft_lower_limit="-0.7153981633974482" soft_upper_limit="3.8569908169872416"/>
  </joint>
  <link name="arm_left_3_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry></collision>
    <inertial><origin xyz="0 0 0"/><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="arm_left_4_joint" type="revolute">
    <parent link="arm_left_3_link"/>
    <child link="arm_left_4_link"/>
    <origin xyz="-0.02 -0.027 0.222" rpy="1.5707963267948966 -1.5707963267948966 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.39269908169872414" upper="2.356194490192345" effort="26" velocity="2.35"/>
    <safety_controller k_position="20" k_velocity="20" soft_lower_limit="-0.32269908169872413" soft_upper_limit="2.286194490192345"/>
  </joint>
  <link name="arm_left_4_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry></collision>
    <inertial><origin xyz="0 0 0"/><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="arm_left_5_joint" type="revolute">
    <parent link="arm_left_4_link"/>
    <child link="arm_left_5_link"/>
    <origin xyz="0.162 -0.02 -0.027" rpy="1.5707963267948966 -1.5707963267948966 -1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="3" velocity="1.95"/>
    <safety_controller k_position="20" k_velocity="20" soft_lower_limit="-2.0743951023931952" soft_upper_limit="2.0743951023931952"/>
  </joint>
  <link name="arm_left_5_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry></collision>
    <inertial><origin xyz="0 0 0"/><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="arm_left_6_joint" type="revolute">
    <parent link="arm_left_5_link"/>
    <child link="arm_left_6_link"/>
    <origin xyz="0 0 -0.15" rpy="0 -1.5707963267948966 -1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.413716694115407" upper="1.413716694115407" effort="6.6" velocity="1.76"/>
    <safety_controller k_position="20" k_velocity="20" soft_lower_limit="-1.3937166941154069" soft_upper_limit="1.3937166941154069"/>
  </joint>
  <link name="arm_left_6_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry></collision>
    <inertial><origin xyz="0 0 0"/><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="arm_left_7_joint" type="revolute">
    <parent link="arm_left_6_link"/>
    <child link="arm_left_7_link"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="6.6" velocity="1.76"/>
    <safety_controller k_position="20" k_velocity="20" soft_lower_limit="-2.0743951023931952" soft_upper_limit="2.0743951023931952"/>
  </joint>
  <link name="arm_left_7_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry></collision>
    <inertial><origin xyz="0 0 0"/><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="arm_left_tool_joint" type="fixed">
    <parent link="arm_left_7_link"/>
    <child link="arm_left_tool_link"/>
    <origin xyz="0 0 -0.0573" rpy="1.5707963267948966 1.5707963267948966 3.141592653589793"/>
  </joint>
  <link name="arm_left_tool_link"/>
  <joint name="gripper_left_coupler_joint" type="fixed">
    <parent link="arm_left_tool_link"/>
    <child link="gripper_left_coupler_link"/>
    <origin xyz="0.01 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>
  </joint>
  <link name="gripper_left_coupler_link">
    <visual><origin xyz="0 0 0.014" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.0275"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.014" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.0275"/></geometry></collision>
    <inertial><origin xyz="0 0 0.014"/><mass value="0.2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="gripper_left_base_joint" type="fixed">
    <parent link="gripper_left_coupler_link"/>
    <child link="gripper_left_base_link"/>
    <origin xyz="0 0 0.02754" rpy="0 0 0"/>
  </joint>
  <link name="gripper_left_base_link">
    <visual><origin xyz="0 0 0.03" rpy="0 0 0"/><geometry><box size="0.06 0.09 0.06"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.03" rpy="0 0 0"/><geometry><box size="0.06 0.09 0.06"/></geometry></collision>
    <inertial><origin xyz="0 0 0.03"/><mass value="0.6"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="gripper_left_grasping_frame_joint" type="fixed">
    <parent link="gripper_left_base_link"/>
    <child link="gripper_left_grasping_frame"/>
    <origin xyz="0 0 0.11" rpy="0 -1.5708 0"/>
  </joint>
  <link name="gripper_left_grasping_frame"/>
  <joint name="gripper_left_finger_joint" type="revolute">
    <parent link="gripper_left_base_link"/>
    <child link="gripper_left_left_outer_knuckle"/>
    <origin xyz="0 -0.0306011 0.054904" rpy="0 0 3.141592653589793"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.8" effort="0.1" velocity="2"/>
  </joint>
  <link name="gripper_left_left_outer_knuckle">
    <visual><origin xyz="0 0.015 0.02" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.05"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0.015 0.02" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.05"/></geometry></collision>
    <inertial><origin xyz="0 0.015 0.02"/><mass value="0.03"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="gripper_left_right_outer_knuckle_joint" type="revolute">
    <parent link="gripper_left_base_link"/>
    <child link="gripper_left_right_outer_knuckle"/>
    <origin xyz="0 0.0306011 0.054904" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.81" effort="0.1" velocity="2"/>
    <mimic joint="gripper_left_finger_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="gripper_left_right_outer_knuckle">
    <visual><origin xyz="0 0.015 0.02" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.05"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0.015 0.02" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.05"/></geometry></collision>
    <inertial><origin xyz="0 0.015 0.02"/><mass value="0.03"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="gripper_left_left_inner_knuckle_joint" type="revolute">
    <parent link="gripper_left_base_link"/>
    <child link="gripper_left_left_inner_knuckle"/>
    <origin xyz="0 -0.0127 0.06142" rpy="0 0 3.141592653589793"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.8757" effort="0.1" velocity="2"/>
    <mimic joint="gripper_left_finger_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="gripper_left_left_inner_knuckle"/>
  <joint name="gripper_left_right_inner_knuckle_joint" type="revolute">
    <parent link="gripper_left_base_link"/>
    <child link="gripper_left_right_inner_knuckle"/>
    <origin xyz="0 0.0127 0.06142" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.8757" effort="0.1" velocity="2"/>
    <mimic joint="gripper_left_finger_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="gripper_left_right_inner_knuckle"/>
  <joint name="arm_right_1_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="arm_right_1_link"/>
    <origin xyz="0.02556 -0.19 -0.171" rpy="0 0 -1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.1780972450961724" upper="1.5707963267948966" effort="43.0" velocity="1.95"/>
    <safety_controller k_position="20" k_velocity="20" soft_lower_limit="-1.1080972450961724" soft_upper_limit="1.5007963267948965"/>
  </joint>
  <link name="arm_right_1_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry></collision>
    <inertial><origin xyz="0 0 0"/><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="arm_right_2_joint" type="revolute">
    <parent link="arm_right_1_link"/>
    <child link="arm_right_2_link"/>
    <origin xyz="0.125 -0.0195 -0.031" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.1780972450961724" upper="1.5707963267948966" effort="43.0" velocity="1.95"/>
    <safety_controller k_position="20" k_velocity="20" soft_lower_limit="-1.1080972450961724" soft_upper_limit="1.5007963267948965"/>
  </joint>
  <link name="arm_right_2_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry></collision>
    <inertial><origin xyz="0 0 0"/><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="arm_right_3_joint" type="revolute">
    <parent link="arm_right_2_link"/>
    <child link="arm_right_3_link"/>
    <origin xyz="0.0895 0 -0.0015" rpy="-1.5707963267948966 0 1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7853981633974483" upper="3.9269908169872414" effort="26" velocity="2.35"/>
    <safety_controller k_position="20" k_velocity="20" soft_lower_limit="-0.7153981633974482" soft_upper_limit="3.8569908169872416"/>
  </joint>
  <link name="arm_right_3_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry></collision>
    <inertial><origin xyz="0 0 0"/><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="arm_right_4_joint" type="revolute">
    <parent link="arm_right_3_link"/>
    <child link="arm_right_4_link"/>
    <origin xyz="-0.02 -0.027 -0.222" rpy="-1.5707963267948966 -1.5707963267948966 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.39269908169872414" upper="2.356194490192345" effort="26" velocity="2.35"/>
    <safety_controller k_position="20" k_velocity="20" soft_lower_limit="-0.32269908169872413" soft_upper_limit="2.286194490192345"/>
  </joint>
  <link name="arm_right_4_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry></collision>
    <inertial><origin xyz="0 0 0"/><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="arm_right_5_joint" type="revolute">
    <parent link="arm_right_4_link"/>
    <child link="arm_right_5_link"/>
    <origin xyz="-0.162 0.02 0.027" rpy="1.5707963267948966 -1.5707963267948966 -1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="3" velocity="1.95"/>
    <safety_controller k_position="20" k_velocity="20" soft_lower_limit="-2.0743951023931952" soft_upper_limit="2.0743951023931952"/>
  </joint>
  <link name="arm_right_5_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry></collision>
    <inertial><origin xyz="0 0 0"/><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="arm_right_6_joint" type="revolute">
    <parent link="arm_right_5_link"/>
    <child link="arm_right_6_link"/>
    <origin xyz="0 0 0.15" rpy="0 -1.5707963267948966 -1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.413716694115407" upper="1.413716694115407" effort="6.6" velocity="1.76"/>
    <safety_controller k_position="20" k_velocity="20" soft_lower_limit="-1.3937166941154069" soft_upper_limit="1.3937166941154069"/>
  </joint>
  <link name="arm_right_6_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry></collision>
    <inertial><origin xyz="0 0 0"/><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="arm_right_7_joint" type="revolute">
    <parent link="arm_right_6_link"/>
    <child link="arm_right_7_link"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="6.6" velocity="1.76"/>
    <safety_controller k_position="20" k_velocity="20" soft_lower_limit="-2.0743951023931952" soft_upper_limit="2.0743951023931952"/>
  </joint>
  <link name="arm_right_7_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.1"/></geometry></collision>
    <inertial><origin xyz="0 0 0"/><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="arm_right_tool_joint" type="fixed">
    <parent link="arm_right_7_link"/>
    <child link="arm_right_tool_link"/>
    <origin xyz="0 0 0.046" rpy="1.5707963267948966 -1.5707963267948966 3.141592653589793"/>
  </joint>
  <link name="arm_right_tool_link"/>
  <joint name="wrist_right_ft_joint" type="fixed">
    <parent link="arm_right_tool_link"/>
    <child link="wrist_right_ft_link"/>
    <origin xyz="0.00785 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>
  </joint>
  <link name="wrist_right_ft_link">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.0225" length="0.0157"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.0225" length="0.0157"/></geometry></collision>
    <inertial><origin xyz="0 0 0"/><mass value="0.1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="wrist_right_tool_joint" type="fixed">
    <parent link="wrist_right_ft_link"/>
    <child link="wrist_right_ft_tool_link"/>
    <origin xyz="0 0 0.012725" rpy="-1.5707963267948966 -1.5707963267948966 0"/>
  </joint>
  <link name="wrist_right_ft_tool_link"/>
  <joint name="gripper_right_coupler_joint" type="fixed">
    <parent link="wrist_right_ft_tool_link"/>
    <child link="gripper_right_coupler_link"/>
    <origin xyz="0.01 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>
  </joint>
  <link name="gripper_right_coupler_link">
    <visual><origin xyz="0 0 0.014" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.0275"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.014" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.0275"/></geometry></collision>
    <inertial><origin xyz="0 0 0.014"/><mass value="0.2"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="gripper_right_base_joint" type="fixed">
    <parent link="gripper_right_coupler_link"/>
    <child link="gripper_right_base_link"/>
    <origin xyz="0 0 0.02754" rpy="0 0 0"/>
  </joint>
  <link name="gripper_right_base_link">
    <visual><origin xyz="0 0 0.03" rpy="0 0 0"/><geometry><box size="0.06 0.09 0.06"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.03" rpy="0 0 0"/><geometry><box size="0.06 0.09 0.06"/></geometry></collision>
    <inertial><origin xyz="0 0 0.03"/><mass value="0.6"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="gripper_right_grasping_frame_joint" type="fixed">
    <parent link="gripper_right_base_link"/>
    <child link="gripper_right_grasping_frame"/>
    <origin xyz="0 0 0.11" rpy="0 -1.5708 0"/>
  </joint>
  <link name="gripper_right_grasping_frame"/>
  <joint name="gripper_right_finger_joint" type="revolute">
    <parent link="gripper_right_base_link"/>
    <child link="gripper_right_left_outer_knuckle"/>
    <origin xyz="0 -0.0306011 0.054904" rpy="0 0 3.141592653589793"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.8" effort="0.1" velocity="2"/>
  </joint>
  <link name="gripper_right_left_outer_knuckle">
    <visual><origin xyz="0 0.015 0.02" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.05"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0.015 0.02" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.05"/></geometry></collision>
    <inertial><origin xyz="0 0.015 0.02"/><mass value="0.03"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="gripper_right_right_outer_knuckle_joint" type="revolute">
    <parent link="gripper_right_base_link"/>
    <child link="gripper_right_right_outer_knuckle"/>
    <origin xyz="0 0.0306011 0.054904" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.81" effort="0.1" velocity="2"/>
    <mimic joint="gripper_right_finger_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="gripper_right_right_outer_knuckle">
    <visual><origin xyz="0 0.015 0.02" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.05"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0.015 0.02" rpy="0 0 0"/><geometry><box size="0.02 0.02 0.05"/></geometry></collision>
    <inertial><origin xyz="0 0.015 0.02"/><mass value="0.03"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="gripper_right_left_inner_knuckle_joint" type="revolute">
    <parent link="gripper_right_base_link"/>
    <child link="gripper_right_left_inner_knuckle"/>
    <origin xyz="0 -0.0127 0.06142" rpy="0 0 3.141592653589793"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.8757" effort="0.1" velocity="2"/>
    <mimic joint="gripper_right_finger_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="gripper_right_left_inner_knuckle"/>
  <joint name="gripper_right_right_inner_knuckle_joint" type="revolute">
    <parent link="gripper_right_base_link"/>
    <child link="gripper_right_right_inner_knuckle"/>
    <origin xyz="0 0.0127 0.06142" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.8757" effort="0.1" velocity="2"/>
    <mimic joint="gripper_right_finger_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="gripper_right_right_inner_knuckle"/>
</robot>
