# 100 ms of latency between the leader and the pipeline is measured as such: the follower lags the leader by
# 100 ms (96.9 ms measured: within one 10 ms tick), with a clear correlation peak.
stream: ../../recordings/so101_bipu_startled.csv
duration: 10
device-delay: 0.1
pass:
  - scores.aggregate_leader_vs_follower.lag.lag_s > 0.09
  - scores.aggregate_leader_vs_follower.lag.lag_s < 0.115
  - scores.aggregate_leader_vs_follower.lag.peak_correlation > 0.9
