# Both LEAP Hands (scenes/hands/leap_hands_bimanual.xml) follow two synthetic OpenXR hands that open, make a fist and
# open again (xr:hands), through one DexBiManualRetargeter (scenes/pipelines/leap_hands_bimanual.yaml: a vector
# optimiser per hand, the joints prefixed left_ / right_), each hand with the scaling factor tuned for the right one
# (leap_open_fist.yaml). Both hands are solved on every tick and scored on their own fingertips.
stream: xr:hands:open,fist,open
scene: ../../scenes/hands/leap_hands_bimanual.xml
pipeline: ../../scenes/pipelines/leap_hands_bimanual.yaml
set: [leap_hands.left.scaling_factor=1.0, leap_hands.right.scaling_factor=1.0]
duration: 6
pass:
  - scores.hands.left.unsolved_ticks == 0
  - scores.hands.right.unsolved_ticks == 0
  - scores.hands.left.all_fingertips_mm.rmse < 35    # 27.7 mm measured
  - scores.hands.right.all_fingertips_mm.rmse < 35   # 28.8 mm measured, as the one-hand scene
  - stats.world_contact_ticks == 0
