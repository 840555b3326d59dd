#pragma once

// The SO-101 pipelines, built in C++ the way Isaac Teleop's docs build them in Python (`build_so101_joint_pipeline`):
// JointStateSource -> JointStateRetargeter -> TensorReorderer -> OutputCombiner {"action"}. The joint pipeline is
// also the worked example of the builder API in the README.

#include <string>
#include <vector>

#include "retarget/core/joint_state.h"
#include "retarget/graph/graph.h"

namespace tb::retarget {

using tb::So101JointNames;  // the joint names: retarget/core/joint_state.h

/// Leaf input: node "leader", input "deviceio_joint_state". Output: "action", six float32 joint targets.
Graph BuildSo101JointPipeline();

/// The task-space variant: JointStateRetargeter in ee_pose mode on `urdf_path` (an SO-101 URDF such as
/// scenes/so101_leader.urdf), ee_link gripper_frame_link, the gripper normalised from an open fraction (open 1,
/// closed 0) to closedness. Output: "action", 8 float32 values [pos_x..quat_w, gripper_value].
/// @throws std::exception if the URDF cannot be loaded.
Graph BuildSo101EePosePipeline(const std::string& urdf_path);

}  // namespace tb::retarget
