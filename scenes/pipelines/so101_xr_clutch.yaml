# An XR controller drives the SO-101 follower in task space through a clutch, after Isaac Teleop's MuJoCo XR
# example (NVIDIA/IsaacTeleop@eb2cbd57:examples/mujoco_xr): squeeze to engage, move, release to reposition the
# hand, squeeze again to carry on from where the arm is; the trigger closes the gripper.
#
#   ControllersSource -> SO101ClutchRetargeter (ee_pose) --+
#                     -> SO101GripperRetargeter (closedness) --+-> TensorReorderer -> action
#                                                                 [x, y, z, qx, qy, qz, qw, gripper]
#
# home_base_T_ee is the end effector (gripper_frame_link of scenes/so101_leader.urdf) at the follower's "home"
# keyframe (shoulder_lift -1.0 rad, every other joint 0), in the base frame: the pose the clutch commands until the
# first squeeze, so the follower starts there. The controller's tracking frame is taken as the base frame (a
# ControllerTransform fed by a world_T_anchor ValueInput would put it elsewhere).

nodes:
  - id: controllers
    kind: ControllersSource

  - id: ee_pose
    kind: SO101ClutchRetargeter
    config:
      home_base_T_ee:
        - [0.840479, -0.040955, 0.540295, 0.150828]
        - [0.048667, 0.998815, 0.000005, -0.000011]
        - [-0.539655, 0.026291, 0.841476, 0.447023]
        - [0, 0, 0, 1]
      input_device: controller_right
      controller_pose: grip
      position_scale: 1.0
      squeeze_threshold: 0.5
    inputs:
      controller_right: [controllers, controller_right]

  - id: gripper
    kind: SO101GripperRetargeter
    config: {input_device: controller_right}
    inputs:
      controller_right: [controllers, controller_right]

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
