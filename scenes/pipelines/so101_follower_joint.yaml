# The SO-101 joint mirror for the MuJoCo follower (teleopbench run --action joint): the leader's five arm joints
# one to one, and the leader's gripper (radians, as Isaac Teleop's SO-101 plugin reports it) mapped onto the
# follower gripper's range [-0.174533, 1.74533] rad by its open fraction, as LeRobot's Isaac Teleop bridge does.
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
      # The leader's gripper radians (Isaac Teleop's plugin: open at tick 2000 = -0.0736311 rad, closed at tick 3000 =
      # 1.4603497 rad) onto the follower's gripper joint, closed at -0.174533 rad and open at 1.745330 rad (the limits
      # of so101_new_calib): follower = -0.174533 + 1.919863 (1.4603497 - leader) / 1.5339808.
      scale: {gripper: -1.2515561}
      offset: {gripper: 1.6531766}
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
