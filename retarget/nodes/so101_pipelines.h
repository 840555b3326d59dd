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

/// The leader's gripper in radians at its open and closed ends: ticks 2000 and 3000 about home 2048 (2π/4096 rad
/// per tick), the gripper range of Isaac Teleop's SO-101 plugin README and the defaults of LeRobot's Isaac Teleop
/// bridge (huggingface/lerobot examples/isaac_teleop_to_so101: gripper_open_rad −0.074, gripper_close_rad 1.460).
inline constexpr double kSo101LeaderGripperOpenRad = -0.0736311;
inline constexpr double kSo101LeaderGripperClosedRad = 1.4603497;

/// The task-space variant: JointStateRetargeter in ee_pose mode on `urdf_path` (an SO-101 URDF such as
/// scenes/so101_leader.urdf), ee_link gripper_frame_link, the gripper normalised from its radians to closedness
/// (gripper_open kSo101LeaderGripperOpenRad, gripper_close kSo101LeaderGripperClosedRad). Output: "action", 8 float32
/// values [pos_x..quat_w, gripper_value].
/// @throws std::exception if the URDF cannot be loaded.
Graph BuildSo101EePosePipeline(const std::string& urdf_path);

}  // namespace tb::retarget
