<!--
  SO-101 follower arm on a table, for teleopbench (MuJoCo 2.2.2). Written for this project; see scenes/README.md.

  Kinematics: the body chain uses the joint origins of scenes/so101_leader.urdf (the values of
  TheRobotStudio/SO-ARM100@fda892cb:Simulation/SO101/so101_new_calib.urdf) digit for digit. Orientations are given
  as the URDF's rpy through euler="r p y" with eulerseq="XYZ" (fixed axes X, then Y, then Z: R = Rz(y) Ry(p) Rx(r),
  the URDF rule), so MuJoCo computes the same rotations our URDF kinematics does. The robot base (base_link) is the
  world frame. The end-effector site "ee" is the URDF's gripper_frame_link (fixed joint gripper_frame_joint, rpy
  0 π 0) - not TRS' "gripperframe" site (so101_new_calib.xml, quat 0.7071 0 0.7071 0), whose orientation differs
  from it by R_y(90°).

  Inertials: those of so101_new_calib.urdf (COM and full inertia in the link frame, order ixx iyy izz ixy ixz iyz).
  Geoms carry no mass.

  Actuators: position servos on every joint, ctrlrange = joint range. MuJoCo 2.2.2 has no <position kv=...>, so they
  are written as <general> actuators with the same meaning: force = kp * (ctrl - q) - kv * qdot, clipped to the force
  range (gain kp, affine bias [0, -kp, -kv]). The file compiles with the "kp998_kv" gains, TRS so101_new_calib.xml
  after PR #141 as TRS writes it: kp 998.22, kv 2.731 inside the actuator, forcerange +-3.35 N.m, joint damping 0.6.
  The gain presets the loader can apply after compiling are declared below as custom numerics
  "gain_preset:<name>" = [kp (N.m/rad), force limit (N.m), joint damping (N.m.s/rad), armature (kg.m^2),
  frictionloss (N.m), optionally kv (N.m.s/rad, inside the actuator)]:
    kp998_kv  - 998.22, 3.35, 0.6,   0.028, 0.052, 2.731  (the default: TRS after #141, kv in the actuator)
    menagerie - 998.22, 2.94, 0.6,   0.028, 0.052, 2.731  (MuJoCo Menagerie robotstudio_so101: +-2.94 N.m, the
                                                           ST-3215's 30 kg.cm stall torque)
    kp998     - 998.22, 3.35, 3.331, 0.028, 0.052         (kv folded into joint damping: speed-capped, see below)
    kp17.8    - 17.8,   3.35, 0.6,   0.028, 0.052         (TRS before #141, ac69024c; joints_properties.xml)
  Folding kv into joint damping (kp998) keeps the damping force outside the +-3.35 N.m force range, so the follower
  cannot move faster than about 3.35 / 3.331 = 1 rad/s, a fifth of the STS3215's no-load speed (about 4.7 rad/s).
  With kv inside the actuator the kv term is clipped with the rest of the servo torque, as on the real servo: far
  from its target the actuator gives its full 3.35 N.m and only the joint damping 0.6 resists, so the speed limit
  is about 3.35 / 0.6 = 5.6 rad/s less friction (step responses measured in scenes/README.md).

  Keyframes: "home" (arm raised clear of the table: shoulder_lift -1.0, the rest 0; the synthetic leaders of
  teleopbench run swing about it) and "rest" (folded over the base as the arm is parked). The free objects keep
  their placed poses and ctrl equals the arm pose, so starting from a keyframe moves nothing.

  Ghost leader: mocap bodies "ghost_<link>" carrying visual-only copies of the follower geoms (contype = conaffinity
  = 0, geom group 3, 1e-6 kg per geom because MuJoCo refuses massless bodies). Mocap bodies take no part in the
  dynamics, whatever their mass; tb::sim::GhostPoser places them each tick
  from the leader's joint positions. Their initial poses below are the follower's link poses at q = 0.

  Collisions: arm geoms (contype 2, conaffinity 1) touch the table and the objects but not each other; the table and
  objects are contype 1, conaffinity 3.
-->
<mujoco model="so101_follower">
  <compiler angle="radian" autolimits="true" eulerseq="XYZ"/>
  <option timestep="0.002" integrator="Euler"/>

  <custom>
    <numeric name="gain_preset:kp998_kv" data="998.22 3.35 0.6 0.028 0.052 2.731"/>
    <numeric name="gain_preset:menagerie" data="998.22 2.94 0.6 0.028 0.052 2.731"/>
    <numeric name="gain_preset:kp998" data="998.22 3.35 3.331 0.028 0.052"/>
    <numeric name="gain_preset:kp17.8" data="17.8 3.35 0.6 0.028 0.052"/>
  </custom>

  <visual>
    <global offwidth="1280" offheight="720"/>
    <quality shadowsize="2048"/>
  </visual>

  <asset>
    <texture name="checker" type="2d" builtin="checker" rgb1="0.25 0.27 0.30" rgb2="0.35 0.37 0.40"
             width="256" height="256"/>
    <material name="floor" texture="checker" texrepeat="8 8" reflectance="0.1"/>
    <material name="printed" rgba="1.0 0.82 0.12 1"/>
    <material name="servo" rgba="0.12 0.12 0.14 1"/>
    <material name="wood" rgba="0.55 0.40 0.26 1"/>
    <material name="ghost" rgba="0.3 0.7 1.0 0.35"/>
  </asset>

  <default>
    <default class="sts3215">
      <joint axis="0 0 1" damping="0.6" armature="0.028" frictionloss="0.052"/>
      <general gaintype="fixed" biastype="affine" gainprm="998.22" biasprm="0 -998.22 -2.731"
               forcerange="-3.35 3.35"/>
    </default>
    <default class="arm">
      <geom contype="2" conaffinity="1" mass="0" material="printed" group="1"/>
    </default>
    <default class="ghost">
      <geom contype="0" conaffinity="0" mass="1e-6" material="ghost" group="3"/>
    </default>
    <default class="object">
      <geom contype="1" conaffinity="3" condim="4" friction="1 0.01 0.001"/>
    </default>
  </default>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 2" dir="-0.3 0.2 -1" diffuse="0.8 0.8 0.8" castshadow="true"/>
    <geom name="floor" type="plane" pos="0 0 -0.75" size="2 2 0.05" material="floor" contype="1" conaffinity="3"/>

    <!-- The table: top surface at z = 0, the robot base sits on it at the world origin. -->
    <geom name="table_top" class="object" type="box" pos="0.25 0 -0.02" size="0.4 0.35 0.02" material="wood"/>
    <geom name="table_leg_1" class="object" type="box" pos="0.6 0.3 -0.39" size="0.025 0.025 0.35" material="wood"/>
    <geom name="table_leg_2" class="object" type="box" pos="0.6 -0.3 -0.39" size="0.025 0.025 0.35" material="wood"/>
    <geom name="table_leg_3" class="object" type="box" pos="-0.1 0.3 -0.39" size="0.025 0.025 0.35" material="wood"/>
    <geom name="table_leg_4" class="object" type="box" pos="-0.1 -0.3 -0.39" size="0.025 0.025 0.35" material="wood"/>

    <!-- A few objects within reach. -->
    <body name="cube" pos="0.25 0.10 0.0151">
      <freejoint name="cube"/>
      <geom name="cube" class="object" type="box" size="0.015 0.015 0.015" mass="0.03" rgba="0.85 0.2 0.2 1"/>
    </body>
    <body name="cylinder" pos="0.22 -0.12 0.0201">
      <freejoint name="cylinder"/>
      <geom name="cylinder" class="object" type="cylinder" size="0.015 0.02" mass="0.03" rgba="0.2 0.6 0.25 1"/>
    </body>
    <body name="ball" pos="0.32 -0.02 0.0201">
      <freejoint name="ball"/>
      <geom name="ball" class="object" type="sphere" size="0.02" mass="0.02" rgba="0.2 0.35 0.85 1"/>
    </body>

    <camera name="front" pos="0.85 0 0.35" xyaxes="0 1 0 -0.3590 0 0.9333" fovy="50"/>
    <camera name="side" pos="0.2 -0.75 0.3" xyaxes="1 0 0 0 0.2577 0.9662" fovy="50"/>
    <camera name="top" pos="0.2 0 1.0" xyaxes="0 -1 0 1 0 0" fovy="55"/>

    <!-- The follower. Body names are the URDF link names. -->
    <body name="base_link">
      <inertial pos="0.0137179 -5.19711e-05 0.0334843" mass="0.147"
                fullinertia="1.14686e-4 1.36117e-4 1.30364e-4 -4.59787e-7 4.97151e-6 9.75275e-8"/>
      <geom name="base" class="arm" type="box" pos="0.0137 0 0.0335" size="0.045 0.035 0.03"/>
      <body name="shoulder_link" pos="0.0388353 -8.97657e-09 0.0624" euler="3.14159 4.18253e-17 -3.14159">
        <inertial pos="-0.0307604 -1.66727e-05 -0.0252713" mass="0.100006"
                  fullinertia="8.3759e-5 8.10403e-5 2.39783e-5 7.55525e-8 -1.16342e-6 1.54663e-7"/>
        <joint name="shoulder_pan" class="sts3215" range="-1.91986 1.91986"/>
        <geom name="shoulder" class="arm" type="capsule" size="0.018" fromto="0 0 0 -0.0303992 -0.0182778 -0.0542"/>
        <body name="upper_arm_link" pos="-0.0303992 -0.0182778 -0.0542" euler="-1.5708 -1.5708 0">
          <inertial pos="-0.0898471 -0.00838224 0.0184089" mass="0.103"
                    fullinertia="4.08002e-5 1.47318e-4 1.42487e-4 -1.97819e-5 -4.03016e-8 8.97326e-9"/>
          <joint name="shoulder_lift" class="sts3215" range="-1.74533 1.74533"/>
          <geom name="upper_arm" class="arm" type="capsule" size="0.016" fromto="0 0 0 -0.11257 -0.028 0"/>
          <body name="lower_arm_link" pos="-0.11257 -0.028 1.73763e-16" euler="-3.63608e-16 8.74301e-16 1.5708">
            <inertial pos="-0.0980701 0.00324376 0.0182831" mass="0.104"
                      fullinertia="2.87438e-5 1.59844e-4 1.4529e-4 7.41152e-6 1.26409e-6 -4.90188e-8"/>
            <joint name="elbow_flex" class="sts3215" range="-1.69 1.69"/>
            <geom name="lower_arm" class="arm" type="capsule" size="0.015" fromto="0 0 0 -0.1349 0.0052 0"/>
            <body name="wrist_link" pos="-0.1349 0.0052 3.62355e-17" euler="4.02456e-15 8.67362e-16 -1.5708">
              <inertial pos="-0.000103312 -0.0386143 0.0281156" mass="0.079"
                        fullinertia="3.68263e-5 2.5391e-5 2.1e-5 1.7893e-8 -5.28128e-8 3.6412e-6"/>
              <joint name="wrist_flex" class="sts3215" range="-1.65806 1.65806"/>
              <geom name="wrist" class="arm" type="capsule" size="0.014" fromto="0 0 0 0 -0.0611 0.0181"/>
              <body name="gripper_link" pos="5.55112e-17 -0.0611 0.0181" euler="1.5708 0.0486795 3.14159">
                <inertial pos="0.000213627 0.000245138 -0.025187" mass="0.087"
                          fullinertia="2.75087e-5 4.33657e-5 3.45059e-5 -3.35241e-7 -5.7352e-6 -5.17847e-8"/>
                <joint name="wrist_roll" class="sts3215" range="-2.74385 2.84121"/>
                <geom name="gripper_body" class="arm" type="box" pos="0 0 -0.025" size="0.02 0.015 0.025"/>
                <geom name="fixed_jaw" class="arm" type="capsule" size="0.006"
                      fromto="-0.006 0 -0.05 -0.0079 -0.000218121 -0.0981274"/>
                <site name="ee" pos="-0.0079 -0.000218121 -0.0981274" euler="0 3.14159 0" size="0.005"
                      rgba="1 0 0 1" group="2"/>
                <body name="moving_jaw_so101_v1_link" pos="0.0202 0.0188 -0.0234"
                      euler="1.5708 -5.24284e-08 -1.41553e-15">
                  <inertial pos="-0.00157495 -0.0300244 0.0192755" mass="0.012"
                            fullinertia="6.61427e-6 1.89032e-6 5.28738e-6 -3.19807e-7 -5.90717e-9 -1.09945e-7"/>
                  <joint name="gripper" class="sts3215" range="-0.174533 1.74533"/>
                  <geom name="moving_jaw" class="arm" type="box" pos="-0.0016 -0.03 0.0193" size="0.005 0.03 0.008"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>

    <!-- The ghost leader: one mocap body per follower link, at the follower's q = 0 link poses. -->
    <body name="ghost_base_link" mocap="true" pos="0 0 0">
      <geom class="ghost" type="box" pos="0.0137 0 0.0335" size="0.045 0.035 0.03"/>
    </body>
    <body name="ghost_shoulder_link" mocap="true" pos="0.0388353 -8.97657e-09 0.0624"
          quat="1.76036379e-12 1.3267949e-06 -1 -1.3267949e-06">
      <geom class="ghost" type="capsule" size="0.018" fromto="0 0 0 -0.0303992 -0.0182778 -0.0542"/>
    </body>
    <body name="ghost_upper_arm_link" mocap="true" pos="0.0692345485 -0.0182778721 0.116599951"
          quat="-0.5 0.500001837 -0.499996837 -0.500001327">
      <geom class="ghost" type="capsule" size="0.016" fromto="0 0 0 -0.11257 -0.028 0"/>
    </body>
    <body name="ghost_lower_arm_link" mocap="true" pos="0.097234135 -0.0182779937 0.229170054"
          quat="2.23685931e-06 2.23686027e-06 -0.707105843 -0.707107719">
      <geom class="ghost" type="capsule" size="0.015" fromto="0 0 0 -0.1349 0.0052 0"/>
    </body>
    <body name="ghost_wrist_link" mocap="true" pos="0.232134135 -0.018277154 0.234370054"
          quat="-0.5 0.500001837 -0.499996837 -0.500001327">
      <geom class="ghost" type="capsule" size="0.014" fromto="0 0 0 0 -0.0611 0.0181"/>
    </body>
    <body name="ghost_gripper_link" mocap="true" pos="0.29323402 -0.000176767448 0.234370327"
          quat="0.706895102 0.0172136298 -0.706899529 -0.017206452">
      <geom class="ghost" type="box" pos="0 0 -0.025" size="0.02 0.015 0.025"/>
      <geom class="ghost" type="capsule" size="0.006" fromto="-0.006 0 -0.05 -0.0079 -0.000218121 -0.0981274"/>
    </body>
    <body name="ghost_moving_jaw_so101_v1_link" mocap="true" pos="0.316633705 0.0176182022 0.25546141"
          quat="0.487677493 0.512023077 -0.512019367 0.487687605">
      <geom class="ghost" type="box" pos="-0.0016 -0.03 0.0193" size="0.005 0.03 0.008"/>
    </body>
  </worldbody>

  <!-- Keyframes. qpos: the three free objects as placed above, then the arm; ctrl holds the arm where it is. -->
  <keyframe>
    <key name="home" qpos="0.25 0.10 0.0151 1 0 0 0  0.22 -0.12 0.0201 1 0 0 0  0.32 -0.02 0.0201 1 0 0 0  0 -1.0 0 0 0 0" ctrl="0 -1.0 0 0 0 0"/>
    <key name="rest" qpos="0.25 0.10 0.0151 1 0 0 0  0.22 -0.12 0.0201 1 0 0 0  0.32 -0.02 0.0201 1 0 0 0  0 -1.7 1.55 0.6 0 0" ctrl="0 -1.7 1.55 0.6 0 0"/>
  </keyframe>

  <actuator>
    <general name="shoulder_pan" class="sts3215" joint="shoulder_pan" ctrlrange="-1.91986 1.91986"/>
    <general name="shoulder_lift" class="sts3215" joint="shoulder_lift" ctrlrange="-1.74533 1.74533"/>
    <general name="elbow_flex" class="sts3215" joint="elbow_flex" ctrlrange="-1.69 1.69"/>
    <general name="wrist_flex" class="sts3215" joint="wrist_flex" ctrlrange="-1.65806 1.65806"/>
    <general name="wrist_roll" class="sts3215" joint="wrist_roll" ctrlrange="-2.74385 2.84121"/>
    <general name="gripper" class="sts3215" joint="gripper" ctrlrange="-0.174533 1.74533"/>
  </actuator>
</mujoco>
