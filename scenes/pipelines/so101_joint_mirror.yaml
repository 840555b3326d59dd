# SO-101 joint mirror: the leader arm's six joints drive the follower's six joints one to one.
#
#   leader (JointStateSource) -> leader_joints (JointStateRetargeter, joint mode)
#     -> action_reorderer (TensorReorderer) -> outputs {action}
#
# The same graph as retarget::BuildSo101JointPipeline() and Isaac Teleop's build_so101_joint_pipeline. Feed it with
#   teleopbench retarget --pipeline scenes/pipelines/so101_joint_mirror.yaml --frames F.frames.jsonl
# where every frame line gives the leaf input "leader" / "deviceio_joint_state" (see
# retarget/pipeline/frames_jsonl.h). The action is six float32 joint targets in the order of output_order.

nodes:
  # The device stream. A frame that misses one of these joints, or flags it invalid, makes "joints" absent for that
  # frame, so the retargeter holds its last targets instead of commanding zero.
  - id: leader
    kind: JointStateSource
    config:
      collection_id: so101_leader
      joint_names: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]

  # Joint mode, identity mapping. device_joints must equal the source's joint_names in the same order: the
  # connection is checked by name. Add scale/offset/sign maps here ({target joint: value}) to calibrate a follower
  # whose zero or direction differs.
  - id: leader_joints
    kind: JointStateRetargeter
    config:
      mode: joint
      device_joints: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]
    inputs:
      joints: [leader, joints]

  # Flattens the joint targets into the action vector. Every label of output_order must come from some input.
  - id: action_reorderer
    kind: TensorReorderer
    config:
      inputs:
        - name: joint_targets
          type: scalar
          elements: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]
      output_order: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]
    inputs:
      joint_targets: [leader_joints, joint_targets]

outputs:
  action: [action_reorderer, output]
