# Both XR controllers' thumbsticks drive a mobile base (scenes/mobile_base.xml) through Isaac Teleop's
# LocomotionRootCmdRetargeter (NVIDIA/IsaacTeleop@eb2cbd57:src/python/isaacteleop/retargeters/locomotion_retargeter.py):
#
#   ControllersSource -> LocomotionRootCmdRetargeter -> TensorReorderer -> action [vel_x, vel_y, rot_vel_z, hip_height]
#
#   vel_x = left_y · movement_scale, vel_y = −left_x · movement_scale (m/s, the base's frame: x forward, y left),
#   rot_vel_z = −right_x (rad/s), hip_height += right_y · dt · rotation_scale every frame, clamped to [0.4, 1.0] m.
#
# dt is the frame period the hip-height integration assumes. Upstream's default is 1/60 s; teleopbench run computes
# the graph at --control-rate (100 Hz by default), so it is set to 0.01 here: the hip then moves at
# right_y · rotation_scale = 0.35 m/s at full stick, as upstream intends at its 60 Hz. Run with --action base,
# e.g. teleopbench run tests/scenarios/mobile_base_locomotion.yaml (--stream xr:thumbsticks).

nodes:
  - id: controllers
    kind: ControllersSource

  - id: locomotion
    kind: LocomotionRootCmdRetargeter
    config:
      initial_hip_height: 0.72
      movement_scale: 0.5
      rotation_scale: 0.35
      dt: 0.01
    inputs:
      controller_left: [controllers, controller_left]
      controller_right: [controllers, controller_right]

  - id: action_reorderer
    kind: TensorReorderer
    config:
      inputs:
        - {name: root_command, type: array, elements: [vel_x, vel_y, rot_vel_z, hip_height]}
      output_order: [vel_x, vel_y, rot_vel_z, hip_height]
    inputs:
      root_command: [locomotion, root_command]

outputs:
  action: [action_reorderer, output]
