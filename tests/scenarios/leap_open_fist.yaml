# The LEAP Hand (scenes/hands/leap_hand/leap_hand_right.xml) follows a synthetic OpenXR right hand that opens, makes
# a fist and opens again (xr:hand:open,fist,open: 0.5 s transitions, 1.5 s holds), retargeted by dex-retargeting's
# vector optimiser (DexHandRetargeter, leap_hand_right.yml). Scored on the fingertips against the retargeting
# targets, the human's wrist -> fingertip vectors times the scaling factor in the hand's base frame.
#
# The scaling factor is the one tests/tune/leap_scaling.yaml finds for this hand: 1.0. dex-retargeting's 1.6 is
# tuned for its webcam keypoints; against this adult-sized hand (19 cm wrist to middle tip) it asks the LEAP's
# fingers to reach 30 cm where they reach 23 cm fully extended, and the fingertip RMSE is 57 mm, almost all of it
# the optimiser's residual. With 1.0 what is left is the fist: the human curls tighter than the LEAP's fingers can
# (their targets are clamped to the joint ranges and the pads stop on the palm).
stream: xr:hand:open,fist,open
scene: ../../scenes/hands/leap_hand/leap_hand_right.xml
pipeline: ../../scenes/pipelines/leap_hand_right_follower.yaml
set: [leap_right.scaling_factor=1.0]
duration: 6
pass:
  - scores.hands.right.unsolved_ticks == 0
  - scores.hands.right.all_fingertips_mm.rmse < 35                         # 28.8 mm measured (57 mm at 1.6)
  - scores.hands.right.fingertips.thumb.follower_vs_target_mm.p95_abs < 35  # 25.4 mm measured
  - scores.hands.right.fingertips.middle.follower_vs_target_mm.p95_abs < 60 # 47.6 mm measured
  - stats.world_contact_ticks == 0
