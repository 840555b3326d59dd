# The LEAP Hand pinches thumb to index, middle and ring finger when a synthetic OpenXR right hand does (thumb and
# finger tips under 5 mm apart in each 1.5 s hold), retargeted by dex-retargeting's DexPilot optimiser
# (leap_hand_right_dexpilot.yml): when the human's thumb-finger distance falls under 3 cm its pinch projection aims
# the robot's at 2 mm. A pinch counts for the human under 20 mm and for the follower under 30 mm between its
# fingertip frames (their pads are wider than a human's). The misses are the transitions: the human is under 20 mm
# before the servos have closed the LEAP's fingers.
stream: xr:hand:open,pinch_index,open,pinch_middle,open,pinch_ring
scene: ../../scenes/hands/leap_hand/leap_hand_right.xml
pipeline: ../../scenes/pipelines/leap_hand_right_dexpilot_follower.yaml
duration: 12
pass:
  - scores.hands.right.unsolved_ticks == 0
  - scores.hands.right.pinch.index.success_rate >= 0.85       # 0.96 measured
  - scores.hands.right.pinch.middle.success_rate >= 0.85      # 0.97 measured
  - scores.hands.right.pinch.ring.success_rate >= 0.85        # 0.97 measured
  - scores.hands.right.pinch.index.follower_median_mm < 10    # 3.8 mm measured
  - scores.hands.right.pinch.middle.follower_median_mm < 10   # 4.4 mm measured
  - scores.hands.right.pinch.ring.follower_median_mm < 10     # 5.9 mm measured
  - stats.world_contact_ticks == 0
