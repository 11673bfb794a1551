<?xml version="1.0"?>
<robot name="ladder_seed0">
  <link name="root">
    <inertial><origin xyz="0 0 -5" rpy="0 0 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="0 0 -5" rpy="0 0 0"/><geometry><box size="0.01 0.01 0.01"/></geometry><material name="root_m"><color rgba="0.6 0.6 0.6 1"/></material></visual>
    <collision><origin xyz="0 0 -5" rpy="0 0 0"/><geometry><box size="0.01 0.01 0.01"/></geometry></collision>
    <contact><lateral_friction value="1"/></contact>
  </link>
  <link name="rail_left">
    <inertial><origin xyz="-0.287949 0.22 1" rpy="0 -0.261799 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="-0.287949 0.22 1" rpy="0 -0.261799 0"/><geometry><box size="0.04 0.03 2.07055"/></geometry><material name="rail_left_m"><color rgba="0.7 0.72 0.75 1"/></material></visual>
    <collision><origin xyz="-0.287949 0.22 1" rpy="0 -0.261799 0"/><geometry><box size="0.04 0.03 2.07055"/></geometry></collision>
    <contact><lateral_friction value="1"/></contact>
  </link>
  <link name="rail_right">
    <inertial><origin xyz="-0.287949 -0.22 1" rpy="0 -0.261799 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="-0.287949 -0.22 1" rpy="0 -0.261799 0"/><geometry><box size="0.04 0.03 2.07055"/></geometry><material name="rail_right_m"><color rgba="0.7 0.72 0.75 1"/></material></visual>
    <collision><origin xyz="-0.287949 -0.22 1" rpy="0 -0.261799 0"/><geometry><box size="0.04 0.03 2.07055"/></geometry></collision>
    <contact><lateral_friction value="1"/></contact>
  </link>
  <link name="tread_0">
    <inertial><origin xyz="-0.516725 0 0.34703" rpy="0 -0.145042 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="-0.516725 0 0.34703" rpy="0 -0.145042 0"/><geometry><box size="0.0824584 0.44 0.03"/></geometry><material name="tread_0_m"><color rgba="0.65 0.65 0.68 1"/></material></visual>
    <collision><origin xyz="-0.516725 0 0.34703" rpy="0 -0.145042 0"/><geometry><box size="0.0824584 0.44 0.03"/></geometry></collision>
    <contact><lateral_friction value="1"/></contact>
  </link>
  <link name="tread_1">
    <inertial><origin xyz="-0.384106 0 0.697994" rpy="0 0.068849 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="-0.384106 0 0.697994" rpy="0 0.068849 0"/><geometry><box size="0.116398 0.44 0.03"/></geometry><material name="tread_1_m"><color rgba="0.65 0.65 0.68 1"/></material></visual>
    <collision><origin xyz="-0.384106 0 0.697994" rpy="0 0.068849 0"/><geometry><box size="0.116398 0.44 0.03"/></geometry></collision>
    <contact><lateral_friction value="1"/></contact>
  </link>
  <link name="tread_2">
    <inertial><origin xyz="-0.300676 0 1.00436" rpy="0 -0.149178 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="-0.300676 0 1.00436" rpy="0 -0.149178 0"/><geometry><box size="0.128951 0.44 0.03"/></geometry><material name="tread_2_m"><color rgba="0.65 0.65 0.68 1"/></material></visual>
    <collision><origin xyz="-0.300676 0 1.00436" rpy="0 -0.149178 0"/><geometry><box size="0.128951 0.44 0.03"/></geometry></collision>
    <contact><lateral_friction value="1"/></contact>
  </link>
  <link name="tread_3">
    <inertial><origin xyz="-0.257041 0 1.36907" rpy="0 -0.0973033 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="-0.257041 0 1.36907" rpy="0 -0.0973033 0"/><geometry><box size="0.123779 0.44 0.03"/></geometry><material name="tread_3_m"><color rgba="0.65 0.65 0.68 1"/></material></visual>
    <collision><origin xyz="-0.257041 0 1.36907" rpy="0 -0.0973033 0"/><geometry><box size="0.123779 0.44 0.03"/></geometry></collision>
    <contact><lateral_friction value="1"/></contact>
  </link>
  <link name="tread_4">
    <inertial><origin xyz="-0.137097 0 1.70298" rpy="0 -0.0231938 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="-0.137097 0 1.70298" rpy="0 -0.0231938 0"/><geometry><box size="0.0979827 0.44 0.03"/></geometry><material name="tread_4_m"><color rgba="0.65 0.65 0.68 1"/></material></visual>
    <collision><origin xyz="-0.137097 0 1.70298" rpy="0 -0.0231938 0"/><geometry><box size="0.0979827 0.44 0.03"/></geometry></collision>
    <contact><lateral_friction value="1"/></contact>
  </link>
  <joint name="rail_left_fix" type="fixed"><parent link="root"/><child link="rail_left"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <joint name="rail_right_fix" type="fixed"><parent link="root"/><child link="rail_right"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <joint name="tread_0_fix" type="fixed"><parent link="root"/><child link="tread_0"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <joint name="tread_1_fix" type="fixed"><parent link="root"/><child link="tread_1"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <joint name="tread_2_fix" type="fixed"><parent link="root"/><child link="tread_2"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <joint name="tread_3_fix" type="fixed"><parent link="root"/><child link="tread_3"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <joint name="tread_4_fix" type="fixed"><parent link="root"/><child link="tread_4"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
</robot>
