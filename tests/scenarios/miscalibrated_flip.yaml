# A mis-wired leader: wrist_roll's sign flipped between the device and the pipeline. The leader-vs-follower
# criterion must fail.
expect: fail
stream: ../../recordings/so101_bipu_startled.csv
duration: 5
device-flip: [wrist_roll]
pass:
  - scores.joints.wrist_roll.leader_vs_follower.error.rmse < 0.01
