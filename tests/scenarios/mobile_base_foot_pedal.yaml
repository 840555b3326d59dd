# A 3-axis foot pedal drives the mobile base through Isaac Teleop's FootPedalRootCmdRetargeter (horizontal mode):
# the synthetic pedal (xr:pedals) presses forward (right pedal 0.5: 0.5 m/s), backward (left 0.5), strafes left
# (right 0.5 with the rudder full left: 0.5 m/s along the base's y), yaws on the rudder alone (0.6 rad/s, about
# 1.1 rad) and drives forward again along the turned heading; every input ramps in 0.2 s and rests 0.5 s between.
# Scored on the base-frame velocities and the hip height, commanded vs achieved: the ramps are followed one time
# constant (25 ms) behind, the plateaus exactly.
stream: xr:pedals
scene: ../../scenes/mobile_base.xml
pipeline: ../../scenes/pipelines/mobile_base_foot_pedal.yaml
action: base
duration: 13
pass:
  - scores.base.vel_x.rmse < 0.03             # 0.0158 m/s measured (the ramps; plateaus exact)
  - scores.base.vel_x.max_abs < 0.1           # 0.0733 m/s measured: the steepest ramp, one time constant behind
  - scores.base.vel_y.rmse < 0.02             # 0.0097 m/s measured
  - scores.base.rot_vel_z.rmse < 0.025        # 0.0121 rad/s measured
  - scores.base.hip_height.p95_abs < 0.001    # 0 m measured: horizontal mode holds the hip at 0.72 m
  - scores.base.vel_x.lag.lag_s < 0.03        # 0.0181 s measured
  - stats.clamped_targets == 0
  - stats.world_contact_ticks == 0
