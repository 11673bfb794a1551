<?xml version="1.0"?>
<robot name="floor">
  <link name="floor">
    <inertial><origin xyz="0 0 -0.1" rpy="0 0 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="30 30 0.2"/></geometry><material name="floor_m"><color rgba="0.5 0.5 0.45 1"/></material></visual>
    <collision><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="30 30 0.2"/></geometry></collision>
    <contact><lateral_friction value="1"/></contact>
  </link>
</robot>
