# Every XR kind in one pipeline, for `teleopbench retarget` (tests/cli/xr_cli_test.sh): the sources, the three
# transforms fed by one world_T_anchor, and each retargeter reading them.
nodes:
  - {id: head, kind: HeadSource}
  - {id: hands, kind: HandsSource}
  - {id: controllers, kind: ControllersSource}
  - {id: pedals, kind: Generic3AxisPedalSource}
  - {id: body, kind: FullBodySource}
  - {id: world_T_anchor, kind: ValueInput, config: {type: TransformMatrix}}
  - id: moved_head
    kind: HeadTransform
    inputs: {head: [head, head], transform: [world_T_anchor, value]}
  - id: moved_hands
    kind: HandTransform
    inputs: {hand_left: [hands, hand_left], hand_right: [hands, hand_right], transform: [world_T_anchor, value]}
  - id: moved_controllers
    kind: ControllerTransform
    inputs:
      controller_left: [controllers, controller_left]
      controller_right: [controllers, controller_right]
      transform: [world_T_anchor, value]
  - id: se3_abs
    kind: Se3AbsRetargeter
    config: {input_device: controller_right}
    inputs: {controller_right: [moved_controllers, controller_right]}
  - id: se3_rel
    kind: Se3RelRetargeter
    config: {input_device: hand_right}
    inputs: {hand_right: [moved_hands, hand_right]}
  - id: gripper
    kind: GripperRetargeter
    inputs: {controller_right: [moved_controllers, controller_right], hand_right: [moved_hands, hand_right]}
  - id: trihand
    kind: TriHandMotionControllerRetargeter
    config: {hand_joint_names: [thumb_rotation, thumb_proximal, thumb_distal, index_proximal, index_distal,
                                middle_proximal, middle_distal]}
    inputs: {controller_left: [moved_controllers, controller_left]}
  - id: trihands
    kind: TriHandBiManualMotionControllerRetargeter
    config:
      left_hand_joint_names: [l_thumb_rotation, l_thumb_proximal, l_thumb_distal, l_index_proximal, l_index_distal,
                              l_middle_proximal, l_middle_distal]
      right_hand_joint_names: [r_thumb_rotation, r_thumb_proximal, r_thumb_distal, r_index_proximal, r_index_distal,
                               r_middle_proximal, r_middle_distal]
      target_joint_names: [l_index_proximal, r_index_proximal]
    inputs: {controller_left: [moved_controllers, controller_left], controller_right: [moved_controllers, controller_right]}
  - id: walk
    kind: LocomotionRootCmdRetargeter
    inputs: {controller_left: [moved_controllers, controller_left], controller_right: [moved_controllers, controller_right]}
  - {id: stand, kind: LocomotionFixedRootCmdRetargeter, config: {hip_height: 0.65}}
  - id: pedal
    kind: FootPedalRootCmdRetargeter
    inputs: {pedals: [pedals, pedals]}
  - id: clutch
    kind: SO101ClutchRetargeter
    config: {home_base_T_ee: [[1, 0, 0, 0.2], [0, 1, 0, 0], [0, 0, 1, 0.1], [0, 0, 0, 1]]}
    inputs: {controller_right: [moved_controllers, controller_right]}
  - id: jaw
    kind: SO101GripperRetargeter
    inputs: {controller_right: [moved_controllers, controller_right]}
outputs:
  head: [moved_head, head]
  body: [body, full_body]
  ee_pose: [se3_abs, ee_pose]
  ee_delta: [se3_rel, ee_delta]
  gripper: [gripper, gripper_command]
  trihand: [trihand, hand_joints]
  trihands: [trihands, hand_joints]
  walk: [walk, root_command]
  stand: [stand, root_command]
  pedal: [pedal, root_command]
  clutch: [clutch, ee_pose]
  jaw: [jaw, gripper_command]
