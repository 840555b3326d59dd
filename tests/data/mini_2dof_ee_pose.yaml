# ee_pose through a file: the URDF path is relative to this file. JointStateSource -> JointStateRetargeter (ee_pose,
# clutch) -> EePoseRateLimiter -> outputs; and the device joints through a JointRateLimiter.
nodes:
  - id: leader
    kind: JointStateSource
    config: {collection_id: mini, joint_names: [j1, j2, gripper]}
  - id: ee
    kind: JointStateRetargeter
    config:
      mode: ee_pose
      device_joints: [j1, j2, gripper]
      urdf_path: mini_2dof.urdf
      ee_link: tool
      gripper_open: 0.0
      gripper_close: 2.0
      clutch: true
    inputs: {joints: [leader, joints]}
  - id: harness
    kind: EePoseRateLimiter
    config: {max_linear_velocity: 0.5, reject_linear_velocity: 2.0, max_consecutive_rejections: 0}
    inputs: {ee_pose: [ee, ee_pose]}
  - id: joint_harness
    kind: JointRateLimiter
    config: {joint_names: [j1, j2, gripper], max_joint_velocity: 1.0, joint_velocity_overrides: {gripper: 4.0}}
    inputs: {joint_targets: [leader, joints]}
outputs:
  ee_pose: [harness, ee_pose]
  commanded: [ee, ee_pose]
  gripper: [ee, gripper_command]
  joints: [joint_harness, joint_targets]
