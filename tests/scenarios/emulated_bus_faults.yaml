# The real SO-101 driver end to end: six emulated STS3215 servos on a pseudo-terminal replay the "bipu startled"
# recording at wall-clock pace, and the bus loses 5 % of the replies and corrupts the checksums of 5 % more. The
# driver retries and marks what it cannot read; the follower still tracks (3.7 mrad measured) and the faults show in
# the device counters. Runs in real time (3 s of wall clock).
stream: emulated:../../recordings/so101_bipu_startled.csv
realtime: true
duration: 3
bus-drop: 0.05
bus-corrupt: 0.05
seed: 3
pass:
  - stats.device.checksum_errors > 0
  - stats.device.timeouts > 0
  - stats.device.ok_reads > 250
  - scores.aggregate_command_vs_follower.error.rmse < 0.01
  - stats.world_contact_ticks == 0
