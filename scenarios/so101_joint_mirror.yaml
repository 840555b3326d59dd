# The default scenario (`teleopbench run` with no scenario): a real, hand-made SO-101 leader recording ("bipu
# startled", recordings/README.md) drives the MuJoCo SO-101 follower through the joint-mirror pipeline for 10 s, filmed
# offscreen with the ghost leader and the HUD, plotted, and scored. The pipeline is the one --action picks (the joint
# mirror so101_follower_joint by default). It states no pass criteria: flags given with it make other runs of it
# (`teleopbench run --action task`); the scenario suite in tests/scenarios/ holds the criteria.
description: The real "bipu startled" SO-101 leader recording mirrored onto the MuJoCo SO-101 follower
scene: so101_follower
stream: ../recordings/so101_bipu_startled.csv
duration: 10
video: true
plots: true
