# Both XR controllers' thumbsticks drive the mobile base through Isaac Teleop's LocomotionRootCmdRetargeter: the
# synthetic sticks (xr:thumbsticks) go forward (left stick up: 0.5 m/s), strafe right (left stick right), yaw left
# (right stick left: 0.8 rad/s), lower the hip from 0.72 to 0.44 m and raise it back (right stick down, then up:
# 0.35 m/s), and drive forward again along the turned heading; every input ramps in 0.2 s and rests between.
# Scored on the base-frame velocities and the hip height, commanded vs achieved.
stream: xr:thumbsticks
scene: ../../scenes/mobile_base.xml
pipeline: ../../scenes/pipelines/mobile_base_locomotion.yaml
action: base
duration: 13.5
pass:
  - scores.base.vel_x.rmse < 0.025            # 0.0123 m/s measured
  - scores.base.vel_y.rmse < 0.02             # 0.0087 m/s measured
  - scores.base.rot_vel_z.rmse < 0.025        # 0.0135 rad/s measured
  - scores.base.hip_height.p95_abs < 0.015    # 0.0096 m measured: the 0.35 m/s hip ramps, 27 ms behind
  - scores.base.hip_height.max_abs < 0.015    # 0.0096 m measured
  - stats.clamped_targets == 0
  - stats.world_contact_ticks == 0
