# The default scenario (`teleopbench run` with no scenario): a real, hand-made SO-101 leader recording ("bipu
# startled", recordings/README.md) drives the MuJoCo SO-101 follower through the joint-mirror pipeline for 10 s, filmed
# offscreen with the ghost leader and the HUD, plotted, and scored.
description: The real "bipu startled" SO-101 leader recording mirrored onto the MuJoCo SO-101 follower
scene: so101_follower
preset: kp998_kv
stream: ../recordings/so101_bipu_startled.csv
pipeline: so101_follower_joint
duration: 10
video: true
plots: true
pass:
  # The faithful follower tracks a human-speed recording within a few mrad (2.2 mrad measured).
  - scores.aggregate_command_vs_follower.error.rmse < 0.01
  - scores.ee.position_mm.p95_abs < 5
  # The arm never touches the table.
  - stats.world_contact_ticks == 0
