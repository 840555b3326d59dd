# The Franka stack pipeline of Isaac Teleop's retargeting-interface docs (Se3AbsRetargeter + GripperRetargeter ->
# TensorReorderer, the controller moved by world_T_anchor) drives the 7-DoF Panda: the synthetic right controller
# (xr:figure8) traces its figure eight 0.5 m in front of the base, 0.4 m up, the gripper pointing down; trigger
# pulls close the fingers (GripperRetargeter's -1 = closed, hence --gripper-input open-signed). The Panda starts at
# its home keyframe, as the stacking environment does; the first second is the settle window.
stream: xr:figure8
scene: ../../scenes/panda_follower.xml
pipeline: ../../scenes/pipelines/franka_stack_xr.yaml
action: task
gripper-joint: finger_joint1
gripper-input: open-signed
x-fl: [0.5, 0, 0.4, 0, 0, 0, 1]
initial-pose: home
duration: 10
pass:
  - stats.ik_not_converged == 0
  - scores.ee.position_mm.rmse < 15          # 10.6 mm measured: the position actuators' sag under gravity
  - scores.ee.orientation_deg.rmse < 3       # 1.37 deg measured
  - scores.ee.target_max_step_mm < 1.5       # 0.89 mm measured
  - stats.world_contact_ticks == 0
