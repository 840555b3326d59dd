# A 3-axis foot pedal drives a mobile base (scenes/mobile_base.xml) through Isaac Teleop's
# FootPedalRootCmdRetargeter in horizontal mode
# (NVIDIA/IsaacTeleop@eb2cbd57:src/python/isaacteleop/retargeters/foot_pedal_retargeter.py):
#
#   Generic3AxisPedalSource -> FootPedalRootCmdRetargeter -> TensorReorderer -> action
#                                                            [vel_x, vel_y, rot_vel_z, hip_height]
#
# With L, R the pedals after the 0.05 deadzone: vel_x = (R − L) · max_linear_vel_mps; a pressed pedal (> 0.1) with
# |rudder| > 0.2 strafes instead (vel_x 0, vel_y = rudder · max_linear_vel_mps · max(L, R)); the rudder alone beyond
# 0.1 yaws (rot_vel_z = rudder · max_angular_vel_radps). The hip stays at max_squat_pos (0.72 m) in horizontal
# mode. Every value is upstream's default, written out. Run with --action base, e.g.
# teleopbench run tests/scenarios/mobile_base_foot_pedal.yaml (--stream xr:pedals).

nodes:
  - id: pedals
    kind: Generic3AxisPedalSource

  - id: foot_pedal
    kind: FootPedalRootCmdRetargeter
    config:
      mode: horizontal
      max_linear_vel_mps: 1.0
      max_angular_vel_radps: 1.0
      min_squat_pos: 0.4
      max_squat_pos: 0.72
      deadzone_threshold: 0.05
      yaw_rudder_threshold: 0.1
      strafe_rudder_threshold: 0.2
      strafe_pedal_pressed_threshold: 0.1
    inputs:
      pedals: [pedals, pedals]

  - id: action_reorderer
    kind: TensorReorderer
    config:
      inputs:
        - {name: root_command, type: array, elements: [vel_x, vel_y, rot_vel_z, hip_height]}
      output_order: [vel_x, vel_y, rot_vel_z, hip_height]
    inputs:
      root_command: [foot_pedal, root_command]

outputs:
  action: [action_reorderer, output]
