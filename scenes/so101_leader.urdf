<?xml version="1.0" encoding="utf-8"?>
<!--
  SO-101 leader arm for teleopbench: kinematics and inertials, primitive visuals, no meshes.

  Written for teleopbench with the exact joint and link-inertial values of
  TheRobotStudio/SO-ARM100@fda892cb:Simulation/SO101/so101_new_calib.urdf (Apache-2.0). Joint names, parent/child
  links, origins, axes and limits are those of so101_new_calib ("new calibration": q = 0 is the middle of each
  joint's range, the upper arm vertical and the forearm horizontal), so a joint-space mirror of the leader drives
  the follower one to one. The gripper keeps the follower jaw's range
  (-0.174533 .. 1.74533 rad); the real leader has a handle and trigger instead.

  gripper_frame_link is the end-effector frame that IsaacTeleop's ee_pose example uses (ee_link
  gripper_frame_link), attached by the fixed joint gripper_frame_joint exactly as in so101_new_calib.

  Visuals are one box per link at its centre of mass, only so a viewer shows something; there are no collision
  geometries. Units: metres, radians, kilograms, kg·m².
-->
<robot name="so101_leader">

  <material name="printed">
    <color rgba="1.0 0.82 0.12 1.0"/>
  </material>

  <link name="base_link">
    <inertial>
      <origin xyz="0.0137179 -5.19711e-05 0.0334843" rpy="0 0 0"/>
      <mass value="0.147"/>
      <inertia ixx="1.14686e-4" ixy="-4.59787e-7" ixz="4.97151e-6" iyy="1.36117e-4" iyz="9.75275e-8" izz="1.30364e-4"/>
    </inertial>
    <visual>
      <origin xyz="0.0137179 -5.19711e-05 0.0334843" rpy="0 0 0"/>
      <geometry><box size="0.09 0.07 0.06"/></geometry>
      <material name="printed"/>
    </visual>
  </link>

  <joint name="shoulder_pan" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0.0388353 -8.97657e-09 0.0624" rpy="3.14159 4.18253e-17 -3.14159"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.91986" upper="1.91986" effort="10" velocity="10"/>
  </joint>

  <link name="shoulder_link">
    <inertial>
      <origin xyz="-0.0307604 -1.66727e-05 -0.0252713" rpy="0 0 0"/>
      <mass value="0.100006"/>
      <inertia ixx="8.3759e-5" ixy="7.55525e-8" ixz="-1.16342e-6" iyy="8.10403e-5" iyz="1.54663e-7" izz="2.39783e-5"/>
    </inertial>
    <visual>
      <origin xyz="-0.0307604 -1.66727e-05 -0.0252713" rpy="0 0 0"/>
      <geometry><box size="0.05 0.04 0.05"/></geometry>
      <material name="printed"/>
    </visual>
  </link>

  <joint name="shoulder_lift" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="-0.0303992 -0.0182778 -0.0542" rpy="-1.5708 -1.5708 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.74533" upper="1.74533" effort="10" velocity="10"/>
  </joint>

  <link name="upper_arm_link">
    <inertial>
      <origin xyz="-0.0898471 -0.00838224 0.0184089" rpy="0 0 0"/>
      <mass value="0.103"/>
      <inertia ixx="4.08002e-5" ixy="-1.97819e-5" ixz="-4.03016e-8" iyy="1.47318e-4" iyz="8.97326e-9" izz="1.42487e-4"/>
    </inertial>
    <visual>
      <origin xyz="-0.0898471 -0.00838224 0.0184089" rpy="0 0 0"/>
      <geometry><box size="0.11 0.03 0.03"/></geometry>
      <material name="printed"/>
    </visual>
  </link>

  <joint name="elbow_flex" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="lower_arm_link"/>
    <origin xyz="-0.11257 -0.028 1.73763e-16" rpy="-3.63608e-16 8.74301e-16 1.5708"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.69" upper="1.69" effort="10" velocity="10"/>
  </joint>

  <link name="lower_arm_link">
    <inertial>
      <origin xyz="-0.0980701 0.00324376 0.0182831" rpy="0 0 0"/>
      <mass value="0.104"/>
      <inertia ixx="2.87438e-5" ixy="7.41152e-6" ixz="1.26409e-6" iyy="1.59844e-4" iyz="-4.90188e-8" izz="1.4529e-4"/>
    </inertial>
    <visual>
      <origin xyz="-0.0980701 0.00324376 0.0182831" rpy="0 0 0"/>
      <geometry><box size="0.13 0.03 0.03"/></geometry>
      <material name="printed"/>
    </visual>
  </link>

  <joint name="wrist_flex" type="revolute">
    <parent link="lower_arm_link"/>
    <child link="wrist_link"/>
    <origin xyz="-0.1349 0.0052 3.62355e-17" rpy="4.02456e-15 8.67362e-16 -1.5708"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.65806" upper="1.65806" effort="10" velocity="10"/>
  </joint>

  <link name="wrist_link">
    <inertial>
      <origin xyz="-0.000103312 -0.0386143 0.0281156" rpy="0 0 0"/>
      <mass value="0.079"/>
      <inertia ixx="3.68263e-5" ixy="1.7893e-8" ixz="-5.28128e-8" iyy="2.5391e-5" iyz="3.6412e-6" izz="2.1e-5"/>
    </inertial>
    <visual>
      <origin xyz="-0.000103312 -0.0386143 0.0281156" rpy="0 0 0"/>
      <geometry><box size="0.03 0.05 0.03"/></geometry>
      <material name="printed"/>
    </visual>
  </link>

  <joint name="wrist_roll" type="revolute">
    <parent link="wrist_link"/>
    <child link="gripper_link"/>
    <origin xyz="5.55112e-17 -0.0611 0.0181" rpy="1.5708 0.0486795 3.14159"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.74385" upper="2.84121" effort="10" velocity="10"/>
  </joint>

  <link name="gripper_link">
    <inertial>
      <origin xyz="0.000213627 0.000245138 -0.025187" rpy="0 0 0"/>
      <mass value="0.087"/>
      <inertia ixx="2.75087e-5" ixy="-3.35241e-7" ixz="-5.7352e-6" iyy="4.33657e-5" iyz="-5.17847e-8" izz="3.45059e-5"/>
    </inertial>
    <visual>
      <origin xyz="0.000213627 0.000245138 -0.025187" rpy="0 0 0"/>
      <geometry><box size="0.04 0.03 0.06"/></geometry>
      <material name="printed"/>
    </visual>
  </link>

  <joint name="gripper_frame_joint" type="fixed">
    <parent link="gripper_link"/>
    <child link="gripper_frame_link"/>
    <origin xyz="-0.0079 -0.000218121 -0.0981274" rpy="0 3.14159 0"/>
  </joint>

  <!-- The end-effector frame: no mass, no geometry. -->
  <link name="gripper_frame_link"/>

  <joint name="gripper" type="revolute">
    <parent link="gripper_link"/>
    <child link="moving_jaw_so101_v1_link"/>
    <origin xyz="0.0202 0.0188 -0.0234" rpy="1.5708 -5.24284e-08 -1.41553e-15"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.174533" upper="1.74533" effort="10" velocity="10"/>
  </joint>

  <link name="moving_jaw_so101_v1_link">
    <inertial>
      <origin xyz="-0.00157495 -0.0300244 0.0192755" rpy="0 0 0"/>
      <mass value="0.012"/>
      <inertia ixx="6.61427e-6" ixy="-3.19807e-7" ixz="-5.90717e-9" iyy="1.89032e-6" iyz="-1.09945e-7" izz="5.28738e-6"/>
    </inertial>
    <visual>
      <origin xyz="-0.00157495 -0.0300244 0.0192755" rpy="0 0 0"/>
      <geometry><box size="0.01 0.06 0.02"/></geometry>
      <material name="printed"/>
    </visual>
  </link>

</robot>
