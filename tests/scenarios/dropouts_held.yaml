# 30 % of the leader's samples lost between the device and the pipeline (171 of the recording's 30 Hz samples with
# this seed): the retargeter holds the last command, so the follower tracks its command (8.0 mrad measured: it steps
# when a sample returns after a gap) and the leader within 40 mrad.
stream: ../../recordings/so101_bipu_startled.csv
duration: 10
device-dropout: 0.3
seed: 7
pass:
  - stats.device_link.dropped > 100
  - scores.aggregate_command_vs_follower.error.rmse < 0.015
  - scores.aggregate_leader_vs_follower.error.rmse < 0.05
