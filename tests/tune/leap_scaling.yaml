# The LEAP Hand follows a synthetic OpenXR right hand that opens, makes a fist and opens again, with dex-retargeting's
# vector config as shipped (scaling_factor 1.6). Tuning the scaling factor against the fingertip error:
#
#   teleopbench tune tests/tune/leap_scaling.yaml --param leap_right.scaling_factor=0.8:1.8 \
#       --objective scores.hands.right.all_fingertips_mm.rmse --budget 16
#
# finds 1.0 for this adult-sized hand (57 mm -> 29 mm; tune_test.sh checks it); tests/scenarios/leap_open_fist.yaml
# runs with it.
stream: xr:hand:open,fist,open
scene: ../../scenes/hands/leap_hand/leap_hand_right.xml
pipeline: ../../scenes/pipelines/leap_hand_right_follower.yaml
duration: 6
