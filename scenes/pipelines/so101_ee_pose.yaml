# SO-101 task-space teleoperation: the leader's joints through URDF forward kinematics to an end-effector pose,
# behind the rate-limiter safety harness.
#
#   leader (JointStateSource) -> leader_ee (JointStateRetargeter, ee_pose) -> harness (EePoseRateLimiter)
#   outputs: ee_pose (limited), commanded (before the harness), gripper (closedness 0..1)
#
# The URDF path is relative to this file. Feed it a leader recording, e.g.
#   teleopbench retarget --pipeline scenes/pipelines/so101_ee_pose.yaml \
#       --frames recordings/so101_bipu_startled.frames.jsonl
# The harness's output is absent until its first valid frame, so it is a graph output here rather than an input of
# a TensorReorderer (whose inputs are required, as upstream's).

nodes:
  - id: leader
    kind: JointStateSource
    config:
      collection_id: so101_leader
      joint_names: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]

  # Every joint on the chain to gripper_frame_link must be a device joint; the gripper is not in the chain and
  # becomes the gripper command. The leader's gripper is radians about its home tick (Isaac Teleop's SO-101 plugin);
  # open and close are the ends of the gripper range of Isaac Teleop's README, 2000..3000 ticks about home 2048,
  # also the defaults of LeRobot's Isaac Teleop bridge, so the command is closedness (0 open .. 1 closed).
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

  # Upstream's defaults (0.25 m/s, 1.5 rad/s), with anomaly rejection above 2 m/s and 10 rad/s.
  - id: harness
    kind: EePoseRateLimiter
    config:
      reject_linear_velocity: 2.0
      reject_angular_velocity: 10.0
    inputs:
      ee_pose: [leader_ee, ee_pose]

outputs:
  ee_pose: [harness, ee_pose]
  commanded: [leader_ee, ee_pose]
  gripper: [leader_ee, gripper_command]
