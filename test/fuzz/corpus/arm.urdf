<?xml version="1.0"?>
<!-- A small arm with every URDF feature the importer reads: materials, inertials,
     visual and collision primitives, revolute, continuous, prismatic and fixed
     joints, limits, a mimic finger. -->
<robot name="arm">
  <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
  <material name="red"><color rgba="1 0 0 0.8"/></material>
  <link name="base">
    <inertial><origin xyz="0 0 0.05" rpy="0 0 0"/><mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.1" length="0.1"/></geometry>
      <material name="grey"/></visual>
    <collision><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.1" length="0.1"/></geometry></collision>
  </link>
  <link name="upper">
    <visual><origin xyz="0 0 0.2" rpy="0 0 1.5707963"/><geometry><box size="0.05 0.05 0.4"/></geometry>
      <material name="red"/></visual>
    <collision><origin xyz="0 0 0.2"/><geometry><box size="0.05 0.05 0.4"/></geometry></collision>
  </link>
  <link name="fore">
    <visual><geometry><sphere radius="0.04"/></geometry><material><color rgba="0 0 1 1"/></material></visual>
    <collision><geometry><sphere radius="0.04"/></geometry></collision>
  </link>
  <link name="hand"/>
  <link name="finger_l"/>
  <link name="finger_r"/>
  <link name="tool"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/><origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" velocity="1.5" effort="50"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="fore"/><origin xyz="0 0 0.4" rpy="0 1.5707963 0"/>
    <axis xyz="0 1 0"/><limit lower="-0.05" upper="2.618" velocity="1.5" effort="50"/>
  </joint>
  <joint name="wrist" type="continuous">
    <parent link="fore"/><child link="hand"/><origin xyz="0 0 0.3"/><axis xyz="1 0 0"/>
  </joint>
  <joint name="finger_l_joint" type="prismatic">
    <parent link="hand"/><child link="finger_l"/><origin xyz="0 0.01 0.05"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.020833" velocity="0.1" effort="10"/>
  </joint>
  <joint name="finger_r_joint" type="prismatic">
    <parent link="hand"/><child link="finger_r"/><origin xyz="0 -0.01 0.05"/><axis xyz="0 1 0"/>
    <limit lower="-0.020833" upper="0" velocity="0.1" effort="10"/>
    <mimic joint="finger_l_joint" multiplier="-1" offset="0"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="hand"/><child link="tool"/><origin xyz="0 0 0.1" rpy="3.14159 0 0"/>
  </joint>
</robot>
