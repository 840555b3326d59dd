# The SO-101 joint mirror for the MuJoCo follower (teleopbench run --action joint): the leader's five arm joints
# one to one, and the gripper mapped from the leader's open fraction (0 closed .. 1 open: the recordings/ traces
# and the synthetic leader) onto the follower gripper's range [-0.174533, 1.74533] rad:
#   gripper = -0.174533 + 1.919863 * open_fraction
# The action labels are the follower's joint names, so every one maps to an actuator of scenes/so101_follower.xml.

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
      scale: {gripper: 1.919863}
      offset: {gripper: -0.174533}
    inputs:
      joints: [leader, joints]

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
