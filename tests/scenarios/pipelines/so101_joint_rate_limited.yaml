# The SO-101 joint mirror (scenes/pipelines/so101_follower_joint.yaml) with a JointRateLimiter behind the
# retargeter: no joint target moves faster than 2 rad/s (0.02 rad per 10 ms tick). Its output is the action itself:
# it is in the follower's joint order already, and an optional output cannot feed a TensorReorderer's required input.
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

  - id: limiter
    kind: JointRateLimiter
    config:
      joint_names: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]
      max_joint_velocity: 2.0
      nominal_dt: 0.01
    inputs:
      joint_targets: [leader_joints, joint_targets]

outputs:
  action: [limiter, joint_targets]  # optional: absent until the first leader frame, as the loop expects
