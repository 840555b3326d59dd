# The joint mirror on the real "cute tapochek ahe" recording (recordings/README.md): 2.4 mrad, p95 1.7 mm measured.
stream: ../../recordings/so101_cute_tapochek_ahe.csv
duration: 10
pass:
  - scores.aggregate_command_vs_follower.error.rmse < 0.005
  - scores.ee.position_mm.p95_abs < 5
  - stats.world_contact_ticks == 0
