<?xml version="1.0"?>
<!--
  Test fixture written for teleopbench (not from any upstream project). A branched tree with every supported joint
  type, axes that are not coordinate axes (one not of unit length), negative axes, fixed joints in the middle of a
  chain, non-trivial origins, and children listed in an order that is neither alphabetical nor urdfdom's:
  the expected depth-first joint order is z_arm, slide, spin, elbow_y, a_side.
  Inertials are there only so that MuJoCo accepts the moving bodies.
-->
<robot name="branched_mixed">
  <link name="base"/>
  <link name="arm">
    <inertial><mass value="0.2"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
  </link>
  <link name="carriage">
    <inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
  </link>
  <link name="mount_link"/>
  <link name="rotor">
    <inertial><mass value="0.05"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
  </link>
  <link name="forearm">
    <inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
  </link>
  <link name="tool"/>
  <link name="side_link">
    <inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
  </link>

  <joint name="z_arm" type="revolute">
    <parent link="base"/><child link="arm"/>
    <origin xyz="0.01 -0.02 0.15" rpy="0.1 -0.2 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="5" velocity="3"/>
  </joint>
  <joint name="a_side" type="revolute">
    <parent link="base"/><child link="side_link"/>
    <origin xyz="-0.05 0.04 0.02" rpy="0 0 1.2"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1" upper="1.5" effort="5" velocity="3"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="arm"/><child link="carriage"/>
    <origin xyz="0.12 0 0.03" rpy="-0.4 0.25 0"/>
    <axis xyz="1 1 0"/>
    <limit lower="-0.05" upper="0.2" effort="20" velocity="0.5"/>
  </joint>
  <joint name="elbow_y" type="revolute">
    <parent link="arm"/><child link="forearm"/>
    <origin xyz="0.2 0.01 -0.02" rpy="1.5708 0 -0.7"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.9" upper="0.8" effort="5" velocity="3"/>
  </joint>
  <joint name="mount" type="fixed">
    <parent link="carriage"/><child link="mount_link"/>
    <origin xyz="0.03 0.02 0.01" rpy="0.5 0.6 -0.7"/>
  </joint>
  <joint name="spin" type="continuous">
    <parent link="mount_link"/><child link="rotor"/>
    <origin xyz="0 0.04 0" rpy="0 0 0"/>
    <axis xyz="0.3 -0.5 0.8"/>
  </joint>
  <joint name="tool_fixed" type="fixed">
    <parent link="forearm"/><child link="tool"/>
    <origin xyz="0.15 0 0" rpy="0 1.5708 0"/>
  </joint>
</robot>
