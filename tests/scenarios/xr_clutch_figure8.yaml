# An XR controller drives the SO-101 in task space through Isaac Teleop's SO101ClutchRetargeter: the synthetic
# right controller (xr:figure8) traces a 8 x 4 cm figure eight in the arm's vertical plane, squeezed from 0.5 to
# 4.5 s and from 5.5 s on, so the clutch releases mid-run while the hand keeps moving and engages again; trigger
# pulls close the gripper. Scored on end-effector tracking and on the largest step of the command: a re-engage that
# jumped to the hand would step by centimetres.
stream: xr:figure8
scene: ../../scenes/so101_follower.xml
pipeline: ../../scenes/pipelines/so101_xr_clutch.yaml
action: task
duration: 10
pass:
  - stats.ik_not_converged == 0
  - scores.ee.position_mm.p95_abs < 2        # 0.28 mm measured
  - scores.ee.target_max_step_mm < 1.5       # 0.89 mm measured: the figure's own speed, no jump
  - stats.world_contact_ticks == 0
