# A mis-calibrated leader: 0.2 rad of offset on elbow_flex between the device and the pipeline. The follower tracks
# its command, but no longer the leader: the leader-vs-follower criterion must fail (0.200 rad measured).
expect: fail
stream: ../../recordings/so101_bipu_startled.csv
duration: 5
device-offset: [elbow_flex=0.2]
pass:
  - scores.joints.elbow_flex.leader_vs_follower.error.rmse < 0.01
