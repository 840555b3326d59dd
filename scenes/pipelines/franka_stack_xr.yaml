# The Franka stack pipeline of Isaac Teleop's retargeting-interface docs (build_franka_stack_pipeline(), from
# stack_ik_abs_env_cfg.py), node for node: the right controller, moved into the world by world_T_anchor, gives the
# end-effector pose (Se3AbsRetargeter, roll offset 90 deg, heading only and pointing down) and the trigger the
# gripper (GripperRetargeter: -1 closed, +1 open; a tracked hand's pinch when no controller is present), flattened
# by a TensorReorderer into [pos_x, pos_y, pos_z, quat_x, quat_y, quat_z, quat_w, gripper_value].
#
# teleopbench run --action task --gripper-input signed drives scenes/panda_follower.xml with it.

nodes:
  - id: controllers
    kind: ControllersSource
  - id: hands
    kind: HandsSource
  - id: world_T_anchor
    kind: ValueInput
    config: {type: TransformMatrix}
  - id: controllers_transformed
    kind: ControllerTransform
    inputs:
      controller_left: [controllers, controller_left]
      controller_right: [controllers, controller_right]
      transform: [world_T_anchor, value]

  - id: ee_pose
    kind: Se3AbsRetargeter
    config:
      input_device: controller_right
      target_offset_roll: 90.0
    inputs:
      controller_right: [controllers_transformed, controller_right]

  - id: gripper
    kind: GripperRetargeter
    config: {hand_side: right}
    inputs:
      controller_right: [controllers_transformed, controller_right]
      hand_right: [hands, hand_right]

  - id: action_reorderer
    kind: TensorReorderer
    config:
      inputs:
        - {name: ee_pose, type: array, elements: [pos_x, pos_y, pos_z, quat_x, quat_y, quat_z, quat_w]}
        - {name: gripper_command, type: scalar, elements: [gripper_value]}
      output_order: [pos_x, pos_y, pos_z, quat_x, quat_y, quat_z, quat_w, gripper_value]
    inputs:
      ee_pose: [ee_pose, ee_pose]
      gripper_command: [gripper, gripper_command]

outputs:
  action: [action_reorderer, output]
