# The joint mirror on the real "bipu startled" recording: the faithful follower tracks a human-speed arm within a few
# mrad (2.2 mrad measured), its end effector within a few mm (p95 1.5 mm), and never touches the table.
stream: ../../recordings/so101_bipu_startled.csv
duration: 10
pass:
  - scores.aggregate_command_vs_follower.error.rmse < 0.005
  - scores.ee.position_mm.p95_abs < 5
  - stats.world_contact_ticks == 0
