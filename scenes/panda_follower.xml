<!--
  A 7-DoF follower for cross-embodiment teleoperation: a Franka Emika Panda made of primitive geoms, for teleopbench
  (MuJoCo 2.2.2). Written for this project; see scenes/README.md.

  Kinematics: Franka's published modified (Craig) Denavit-Hartenberg parameters of the Panda arm, one row per joint i
  giving a_(i-1), d_i, alpha_(i-1):
      joint 1: a 0       d 0.333  alpha 0        joint 5: a -0.0825  d 0.384  alpha -π/2
      joint 2: a 0       d 0      alpha -π/2     joint 6: a 0        d 0      alpha  π/2
      joint 3: a 0       d 0.316  alpha  π/2     joint 7: a 0.088    d 0      alpha  π/2
      joint 4: a 0.0825  d 0      alpha  π/2     flange:  a 0        d 0.107  alpha 0
  The frame of link i in link i-1 is RotX(alpha) TransX(a) TransZ(d) RotZ(q_i), so each body below has
  pos = (a, -d sin(alpha), d cos(alpha)), orientation RotX(alpha) and a hinge about its z axis.
  Joint limits (rad) are Franka's published ones. The hand is mounted on the flange turned by -π/4 about z, and the
  end-effector site "ee" is Franka's TCP, 0.1034 m along the hand's z axis (between the fingertips).

  Dynamics are approximate: link masses are the commonly quoted identified values (Panda link 1..7: 4.97, 0.646,
  3.228, 3.587, 1.225, 1.666, 0.735 kg; hand 0.73 kg), inertias follow from the primitive geoms. Actuators are
  position servos with forcerange at Franka's joint torque limits (87 N·m for joints 1-4, 12 N·m for 5-7) and gains
  chosen for this scene (kp 2000 / 500, joint damping 40 / 10, armature 0.1): stable at the 2 ms Euler step with
  damping ratio about 0.6. The two fingers are slide joints tied by an equality constraint, driven by one position
  actuator "gripper" (0 = closed, 0.04 m = open).

  The robot base (link0) is the world frame.
-->
<mujoco model="panda_follower">
  <compiler angle="radian" autolimits="true" eulerseq="XYZ"/>
  <option timestep="0.002" integrator="Euler"/>

  <visual>
    <global offwidth="1280" offheight="720"/>
    <quality shadowsize="2048"/>
  </visual>

  <asset>
    <texture name="checker" type="2d" builtin="checker" rgb1="0.25 0.27 0.30" rgb2="0.35 0.37 0.40"
             width="256" height="256"/>
    <material name="floor" texture="checker" texrepeat="8 8" reflectance="0.1"/>
    <material name="white" rgba="0.92 0.92 0.92 1"/>
    <material name="dark" rgba="0.2 0.2 0.22 1"/>
    <material name="wood" rgba="0.55 0.40 0.26 1"/>
  </asset>

  <default>
    <default class="panda">
      <geom contype="2" conaffinity="1" material="white" group="1"/>
      <default class="big">
        <joint axis="0 0 1" damping="40" armature="0.1"/>
        <position kp="2000" forcerange="-87 87"/>
      </default>
      <default class="small">
        <joint axis="0 0 1" damping="10" armature="0.1"/>
        <position kp="500" forcerange="-12 12"/>
      </default>
      <default class="finger">
        <joint type="slide" range="0 0.04" damping="5" armature="0.01"/>
        <geom material="dark" condim="4" friction="1 0.01 0.001"/>
      </default>
    </default>
    <default class="object">
      <geom contype="1" conaffinity="3" condim="4" friction="1 0.01 0.001"/>
    </default>
  </default>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 3" dir="-0.3 0.2 -1" diffuse="0.8 0.8 0.8" castshadow="true"/>
    <geom name="floor" type="plane" size="3 3 0.05" material="floor" contype="1" conaffinity="3"/>
    <geom name="table_top" class="object" type="box" pos="0.55 0 0.19" size="0.2 0.3 0.02" material="wood"/>
    <geom name="table_base" class="object" type="box" pos="0.55 0 0.085" size="0.15 0.25 0.085" material="wood"/>
    <body name="cube" pos="0.5 0 0.235">
      <freejoint name="cube"/>
      <geom name="cube" class="object" type="box" size="0.025 0.025 0.025" mass="0.1" rgba="0.85 0.2 0.2 1"/>
    </body>

    <camera name="front" pos="1.8 0 0.9" xyaxes="0 1 0 -0.3 0 0.954" fovy="50"/>
    <camera name="side" pos="0.4 -1.8 0.8" xyaxes="1 0 0 0 0.3 0.954" fovy="50"/>
    <camera name="top" pos="0.4 0 2.2" xyaxes="0 -1 0 1 0 0" fovy="55"/>

    <body name="link0">
      <geom name="link0" class="panda" type="cylinder" pos="0 0 0.07" size="0.07 0.07" mass="0.63"/>
      <body name="link1" pos="0 0 0.333">
        <joint name="joint1" class="big" range="-2.8973 2.8973"/>
        <geom name="link1" class="panda" type="capsule" size="0.06" fromto="0 0 -0.19 0 0 0" mass="4.97"/>
        <body name="link2" pos="0 0 0" euler="-1.5707963267948966 0 0">
          <joint name="joint2" class="big" range="-1.7628 1.7628"/>
          <geom name="link2" class="panda" type="capsule" size="0.06" fromto="0 0 0 0 -0.2 0" mass="0.646"/>
          <body name="link3" pos="0 -0.316 0" euler="1.5707963267948966 0 0">
            <joint name="joint3" class="big" range="-2.8973 2.8973"/>
            <geom name="link3" class="panda" type="capsule" size="0.055" fromto="0 0 -0.12 0.0825 0 0"
                  mass="3.228"/>
            <body name="link4" pos="0.0825 0 0" euler="1.5707963267948966 0 0">
              <joint name="joint4" class="big" range="-3.0718 -0.0698"/>
              <geom name="link4" class="panda" type="capsule" size="0.055" fromto="0 0 0 -0.0825 0.08 0"
                    mass="3.587"/>
              <body name="link5" pos="-0.0825 0.384 0" euler="-1.5707963267948966 0 0">
                <joint name="joint5" class="small" range="-2.8973 2.8973"/>
                <geom name="link5" class="panda" type="capsule" size="0.05" fromto="0 0 -0.26 0 0 -0.03"
                      mass="1.225"/>
                <body name="link6" pos="0 0 0" euler="1.5707963267948966 0 0">
                  <joint name="joint6" class="small" range="-0.0175 3.7525"/>
                  <geom name="link6" class="panda" type="capsule" size="0.045" fromto="0 0 0 0.088 0 0"
                        mass="1.666"/>
                  <body name="link7" pos="0.088 0 0" euler="1.5707963267948966 0 0">
                    <joint name="joint7" class="small" range="-2.8973 2.8973"/>
                    <geom name="link7" class="panda" type="cylinder" size="0.04 0.03" pos="0 0 0.07" mass="0.735"
                          material="dark"/>
                    <body name="hand" pos="0 0 0.107" euler="0 0 -0.7853981633974483">
                      <geom name="hand" class="panda" type="box" pos="0 0 0.03" size="0.025 0.1 0.03" mass="0.73"/>
                      <site name="ee" pos="0 0 0.1034" size="0.005" rgba="1 0 0 1" group="2"/>
                      <body name="left_finger" pos="0 0 0.0584">
                        <joint name="finger_joint1" class="finger" axis="0 1 0"/>
                        <geom name="left_finger" class="finger" type="box" pos="0 0.01 0.025"
                              size="0.01 0.01 0.025" mass="0.015"/>
                      </body>
                      <body name="right_finger" pos="0 0 0.0584">
                        <joint name="finger_joint2" class="finger" axis="0 -1 0"/>
                        <geom name="right_finger" class="finger" type="box" pos="0 -0.01 0.025"
                              size="0.01 0.01 0.025" mass="0.015"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <equality>
    <joint name="fingers" joint1="finger_joint1" joint2="finger_joint2" polycoef="0 1 0 0 0"/>
  </equality>

  <!-- Franka's "ready" pose; joint4 = 0 is outside its range, so runs start from here. -->
  <keyframe>
    <key name="home" qpos="0.5 0 0.235 1 0 0 0  0 -0.785398 0 -2.356194 0 1.570796 0.785398 0.04 0.04"
         ctrl="0 -0.785398 0 -2.356194 0 1.570796 0.785398 0.04"/>
  </keyframe>

  <actuator>
    <position name="joint1" class="big" joint="joint1" ctrlrange="-2.8973 2.8973"/>
    <position name="joint2" class="big" joint="joint2" ctrlrange="-1.7628 1.7628"/>
    <position name="joint3" class="big" joint="joint3" ctrlrange="-2.8973 2.8973"/>
    <position name="joint4" class="big" joint="joint4" ctrlrange="-3.0718 -0.0698"/>
    <position name="joint5" class="small" joint="joint5" ctrlrange="-2.8973 2.8973"/>
    <position name="joint6" class="small" joint="joint6" ctrlrange="-0.0175 3.7525"/>
    <position name="joint7" class="small" joint="joint7" ctrlrange="-2.8973 2.8973"/>
    <position name="gripper" class="finger" joint="finger_joint1" kp="200" forcerange="-70 70" ctrlrange="0 0.04"/>
  </actuator>
</mujoco>
