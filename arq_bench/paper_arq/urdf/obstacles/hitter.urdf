<?xml version="1.0"?>
<robot name="hitter">
  <link name="hitter">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1.5"/><inertia ixx="0.03125" ixy="0" ixz="0" iyy="0.0125" iyz="0" izz="0.02125"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.1 0.4 0.3"/></geometry><material name="hitter_m"><color rgba="0.8 0.3 0.2 1"/></material></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.1 0.4 0.3"/></geometry></collision>
    <contact><lateral_friction value="1"/></contact>
  </link>
</robot>
