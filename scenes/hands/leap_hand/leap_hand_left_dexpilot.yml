# dex-retargeting config for the LEAP Hand (left), from dexsuite/dex-retargeting @ 3f56141bc8bd2760d5e452e382937269554ebb21
# (v0.5.0), src/dex_retargeting/configs/teleop/leap_hand_left_dexpilot.yml. Changed: this header, and urdf_path (upstream:
# leap_hand/leap_hand_left.urdf), which teleopbench resolves relative to this file.
# MIT licence, Copyright (c) 2023 Yuzhe Qin: see LICENSE in this folder.
retargeting:
  type: DexPilot
  urdf_path: leap_hand_left.urdf

  # Target refers to the retargeting target, which is the robot hand
  wrist_link_name: "base"
  finger_tip_link_names: [ "thumb_tip_head", "index_tip_head", "middle_tip_head", "ring_tip_head" ]
  scaling_factor: 1.6

  # A smaller alpha means stronger filtering, i.e. more smooth but also larger latency
  low_pass_alpha: 0.2
