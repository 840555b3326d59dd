# SO-101 task-space teleoperation for the MuJoCo follower (teleopbench run --action task): the leader's joints
# through forward kinematics of scenes/so101_leader.urdf to gripper_frame_link, flattened with the gripper
# closedness (the leader's gripper radians between open, tick 2000, and closed, tick 3000: 0 open .. 1 closed)
# into the 8-D action
# [x, y, z, qx, qy, qz, qw, gripper] that the follower's differential IK consumes.

nodes:
  - id: leader
    kind: JointStateSource
    config:
      collection_id: so101_leader
      joint_names: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]

  - id: leader_ee
    kind: JointStateRetargeter
    config:
      mode: ee_pose
      device_joints: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]
      urdf_path: ../so101_leader.urdf
      ee_link: gripper_frame_link
      gripper_joint: gripper
      gripper_open: -0.0736311   # (2000 - 2048) ticks * 2pi/4096
      gripper_close: 1.4603497   # (3000 - 2048) ticks * 2pi/4096
    inputs:
      joints: [leader, joints]

  - id: action_reorderer
    kind: TensorReorderer
    config:
      inputs:
        - {name: ee_pose, type: array, elements: [pos_x, pos_y, pos_z, quat_x, quat_y, quat_z, quat_w]}
        - {name: gripper_command, type: scalar, elements: [gripper_value]}
      output_order: [pos_x, pos_y, pos_z, quat_x, quat_y, quat_z, quat_w, gripper_value]
    inputs:
      ee_pose: [leader_ee, ee_pose]
      gripper_command: [leader_ee, gripper_command]

outputs:
  action: [action_reorderer, output]
