#pragma once

// XR pipeline builders, written as Isaac Teleop's docs write them in Python.

#include "retarget/graph/graph.h"

namespace tb::retarget {

/// build_franka_stack_pipeline() of Isaac Teleop's retargeting-interface docs (from stack_ik_abs_env_cfg.py): the
/// right controller, moved by a world_T_anchor ValueInput, gives the end-effector pose (Se3AbsRetargeter, roll
/// offset 90 deg) and, with the right hand, the gripper (GripperRetargeter), flattened into the action
/// [pos_x, pos_y, pos_z, quat_x, quat_y, quat_z, quat_w, gripper_value]. The same graph as
/// scenes/pipelines/franka_stack_xr.yaml.
Graph BuildFrankaStackPipeline();

}  // namespace tb::retarget
