#pragma once

// The SO-101 joint-mirror pipeline, built in C++ the way Isaac Teleop's docs build it in Python
// (`build_so101_joint_pipeline`): JointStateSource -> JointStateRetargeter (joint mode) -> TensorReorderer ->
// OutputCombiner {"action"}. Also the worked example of the builder API in the README.

#include <string>
#include <vector>

#include "retarget/graph/graph.h"

namespace tb::retarget {

/// shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper.
const std::vector<std::string>& So101JointNames();

/// Leaf input: node "leader", input "deviceio_joint_state". Output: "action", six float32 joint targets.
Graph BuildSo101JointPipeline();

}  // namespace tb::retarget
