# The right LEAP Hand from OpenXR hand tracking: HandsSource -> DexHandRetargeter with dex-retargeting's vector
# optimiser (scenes/hands/leap_hand/leap_hand_right.yml: the four wrist -> fingertip vectors, scaling 1.6, filter
# alpha 0.2). The frame transform is the one Isaac Teleop's examples use for dex-urdf hands, right for the LEAP
# files' base frame (+X out of the palm, +Z toward the fingertips). The output is the hand's 16 joints in
# dex-retargeting's order: 1, 0, 2, 3, 12, 13, 14, 15, 5, 4, 6, 7, 9, 8, 10, 11 (rad).
#
#   teleopbench retarget --pipeline scenes/pipelines/leap_hand_right_dex.yaml --frames HANDS.jsonl

nodes:
  - id: hands
    kind: HandsSource
  - id: leap_right
    kind: DexHandRetargeter
    config:
      hand_retargeting_config: ../hands/leap_hand/leap_hand_right.yml
      hand_urdf: ../hands/leap_hand/leap_hand_right.urdf
      handtracking_to_baselink_frame_transform: [[0, -1, 0], [-1, 0, 0], [0, 0, -1]]
      hand_side: right
    inputs:
      hand_right: [hands, hand_right]
outputs:
  hand_joints: [leap_right, hand_joints]
