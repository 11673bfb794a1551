<?xml version="1.0"?>
<robot name="wall">
  <link name="wall">
    <inertial><origin xyz="0.5 0 1.5" rpy="0 0 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="0.5 0 1.5" rpy="0 0 0"/><geometry><box size="1 4 3"/></geometry><material name="wall_m"><color rgba="0.85 0.8 0.7 1"/></material></visual>
    <collision><origin xyz="0.5 0 1.5" rpy="0 0 0"/><geometry><box size="1 4 3"/></geometry></collision>
    <contact><lateral_friction value="1"/></contact>
  </link>
</robot>
