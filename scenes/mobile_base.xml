<!--
  A small mobile base with a hip-height slide, for the locomotion retargeters' root command
  [vel_x, vel_y, rot_vel_z, hip_height] (Isaac Teleop's convention: velocities in the base's own frame, x forward,
  y left, yaw rate about z; NVIDIA/IsaacTeleop@eb2cbd57:src/python/isaacteleop/retargeters/locomotion_retargeter.py).
  Driven through sim::BaseAction (sim/mujoco/base_action.h), which rotates the base-frame command into the world
  every tick.

  Degrees of freedom, all relative to the world (one body, three joints, applied in order: MuJoCo composes a body's
  joints in the order they are listed, so the two slides move along the world's x and y and the hinge turns the body
  about the world's z axis through the body origin; mjModel/"Kinematic tree" in the MuJoCo documentation):
    base_x, base_y   slides (m), velocity actuators base_x_vel, base_y_vel (world-frame m/s)
    base_yaw         hinge about z (rad, unlimited), velocity actuator base_yaw_vel (rad/s)
    hip_height       vertical slide of the torso (m), range [0.4, 1.0], position actuator hip_height_pos; the joint
                     value is the hip's height above the floor (ref 0.72: the body is placed at z = 0.72 when
                     qpos = 0.72, the locomotion retargeters' standing height)

  Nothing touches anything: every geom has contype = conaffinity = 0 (the floor too), so the score measures the
  actuators' tracking, not friction or wheel slip. Gravity is off: the base has no vertical degree of freedom, so
  gravity would only load the hip slide, and a real hip servo carries the torso's weight with a feed-forward term;
  switching gravity off is that compensation, exact (MuJoCo 2.2.2 has no per-body gravcomp).

  Gains. A velocity actuator's force is kv (ctrl - qvel) (MuJoCo documentation, actuator/velocity), so on a free
  mass M a velocity step is followed with the time constant tau = M / kv:
    translation: M = 30 kg (base 22 kg + torso 8 kg, all carried by both slides), kv = 1200 N.s/m -> tau = 25 ms;
                 a 1 m/s step reaches 95 % in 3 tau = 75 ms and 98 % in 0.1 s (peak force 1200 N)
    yaw:         Izz = 1.10 kg.m^2 about the yaw axis (chassis 0.87, wheels 0.19, torso 0.04), kv = 45 N.m.s/rad
                 -> tau = 24 ms, the same response
  Every mass is symmetric about the yaw axis, so turning puts no force on the slides and translating no torque on
  the hinge: the three axes are decoupled.
    hip:         position actuator kp = 28800 N/m on the torso (m = 8 kg) and joint damping 960 N.s/m: natural
                 frequency sqrt(kp / m) = 60 rad/s, damping ratio 960 / (2 sqrt(kp m)) = 1 (critical), so a step
                 settles within 2 % in about 5.8 / 60 = 0.1 s with no overshoot; a ramp is followed 2 / 60 = 33 ms
                 behind.
  Explicit Euler at 2 ms is far inside its stability limit on all four (dt kv / M = 0.08, dt omega = 0.12; MuJoCo's
  Euler integrates joint damping implicitly). Timestep 2 ms: 5 substeps of a 100 Hz control tick.
-->
<mujoco model="mobile_base">
  <compiler angle="radian"/>
  <option timestep="0.002" integrator="Euler" gravity="0 0 0"/>

  <visual>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/>
  </visual>

  <default>
    <geom contype="0" conaffinity="0"/>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.82 0.82" rgb2="0.72 0.72 0.72" width="256"
             height="256"/>
    <material name="grid" texture="grid" texrepeat="8 8"/>
  </asset>

  <worldbody>
    <light pos="0 0 4" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="10 10 0.05" material="grid"/>
    <camera name="overview" pos="-3 -3 2.5" xyaxes="1 -1 0 0.4 0.4 1"/>
    <!-- "front", the camera teleopbench run films by default: the base from ahead of the start, the floor in view. -->
    <camera name="front" pos="3 0 1.6" xyaxes="0 1 0 -0.45 0 0.9"/>

    <body name="base" pos="0 0 0">
      <joint name="base_x" type="slide" axis="1 0 0"/>
      <joint name="base_y" type="slide" axis="0 1 0"/>
      <joint name="base_yaw" type="hinge" axis="0 0 1"/>
      <geom name="chassis" type="box" size="0.3 0.2 0.06" pos="0 0 0.14" mass="20" rgba="0.25 0.35 0.6 1"/>
      <!-- Wheels are visual only (nothing collides); the front pair is orange to show the base's +x. -->
      <geom name="wheel_fl" type="cylinder" size="0.08 0.03" pos="0.2 0.23 0.08" euler="1.5708 0 0" mass="0.5"
            rgba="0.9 0.5 0.1 1"/>
      <geom name="wheel_fr" type="cylinder" size="0.08 0.03" pos="0.2 -0.23 0.08" euler="1.5708 0 0" mass="0.5"
            rgba="0.9 0.5 0.1 1"/>
      <geom name="wheel_rl" type="cylinder" size="0.08 0.03" pos="-0.2 0.23 0.08" euler="1.5708 0 0" mass="0.5"
            rgba="0.15 0.15 0.15 1"/>
      <geom name="wheel_rr" type="cylinder" size="0.08 0.03" pos="-0.2 -0.23 0.08" euler="1.5708 0 0" mass="0.5"
            rgba="0.15 0.15 0.15 1"/>

      <body name="torso" pos="0 0 0.72">
        <joint name="hip_height" type="slide" axis="0 0 1" limited="true" range="0.4 1.0" ref="0.72"
               damping="960"/>
        <geom name="pelvis" type="box" size="0.1 0.15 0.05" mass="2" rgba="0.6 0.6 0.65 1"/>
        <geom name="leg" type="capsule" fromto="0 0 0 0 0 -0.3" size="0.04" mass="1" rgba="0.5 0.5 0.55 1"/>
        <geom name="chest" type="capsule" fromto="0 0 0.08 0 0 0.4" size="0.1" mass="4" rgba="0.8 0.8 0.85 1"/>
        <geom name="head" type="sphere" size="0.08" pos="0 0 0.55" mass="1" rgba="0.8 0.8 0.85 1"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="base_x_vel" joint="base_x" kv="1200" ctrllimited="true" ctrlrange="-2 2"/>
    <velocity name="base_y_vel" joint="base_y" kv="1200" ctrllimited="true" ctrlrange="-2 2"/>
    <velocity name="base_yaw_vel" joint="base_yaw" kv="45" ctrllimited="true" ctrlrange="-3 3"/>
    <position name="hip_height_pos" joint="hip_height" kp="28800" ctrllimited="true" ctrlrange="0.4 1.0"/>
  </actuator>

  <keyframe>
    <!-- Standing at the origin, facing +x, at the retargeters' standing hip height 0.72 m, still. -->
    <key name="home" qpos="0 0 0 0.72" ctrl="0 0 0 0.72"/>
  </keyframe>
</mujoco>
