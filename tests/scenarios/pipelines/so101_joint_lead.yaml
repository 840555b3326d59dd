# The SO-101 joint mirror (scenes/pipelines/so101_follower_joint.yaml) with a JointLeadCompensator behind the
# retargeter: each joint is predicted lead_s ahead (0 here: tuned by teleopbench tune, or set with --set lead.lead_s=S).
nodes:
  - id: leader
    kind: JointStateSource
    config:
      collection_id: so101_leader
      joint_names: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]

  - id: leader_joints
    kind: JointStateRetargeter
    config:
      mode: joint
      device_joints: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]
      scale: {gripper: -1.2515561}  # the leader's gripper radians onto the follower's (so101_follower_joint.yaml)
      offset: {gripper: 1.6531766}
    inputs:
      joints: [leader, joints]

  - id: lead
    kind: JointLeadCompensator
    config:
      joint_names: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]
      lead_s: 0.0
    inputs:
      joint_targets: [leader_joints, joint_targets]

  - id: action_reorderer
    kind: TensorReorderer
    config:
      inputs:
        - name: joint_targets
          type: scalar
          elements: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]
      output_order: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]
    inputs:
      joint_targets: [lead, joint_targets]

outputs:
  action: [action_reorderer, output]
