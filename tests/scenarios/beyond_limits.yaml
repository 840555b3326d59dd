# The bipu recording drives wrist_flex beyond the follower's joint range (the leader arm's range is wider): the
# report counts those ticks (853 of 1001), and a criterion that forbids them must fail.
expect: fail
stream: ../../recordings/so101_bipu_startled.csv
duration: 10
pass:
  - stats.limit_excess.wrist_flex.ticks == 0
