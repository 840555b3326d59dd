# Cross-embodiment: the SO-101 leader's end-effector pose (URDF forward kinematics in the ee_pose pipeline) drives
# the 7-DoF Panda through differential IK, position only (the two hands' frames differ), scaled 1.5x and placed
# in the Panda's workspace above its table.
stream: ../../recordings/so101_bipu_startled.csv
scene: ../../scenes/panda_follower.xml
action: task
gripper-joint: finger_joint1
x-fl: [0.3, 0, 0.2, 0, 0, 0, 1]
workspace-scale: 1.5
ik-orientation-weight: 0
duration: 10
pass:
  - stats.ik_not_converged == 0
  - scores.ee.position_mm.rmse < 30     # 14.5 mm measured
  - stats.world_contact_ticks == 0
