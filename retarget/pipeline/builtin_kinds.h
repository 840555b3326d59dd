#pragma once

// The built-in node kinds, registered by RegisterBuiltInKinds (node_registry.h) and split by family so that each
// file reads the configuration of the nodes it includes.

#include "retarget/pipeline/node_registry.h"

namespace tb::pipeline::internal {

/// GripperRetargeter, TriHandMotionControllerRetargeter, TriHandBiManualMotionControllerRetargeter,
/// LocomotionRootCmdRetargeter, LocomotionFixedRootCmdRetargeter, FootPedalRootCmdRetargeter and
/// SO101GripperRetargeter (xr_command_kinds.cc).
void RegisterXrCommandKinds(NodeRegistry& registry);

/// The XR sources and transforms, Se3AbsRetargeter, Se3RelRetargeter and SO101ClutchRetargeter (xr_pose_kinds.cc).
void RegisterXrPoseKinds(NodeRegistry& registry);

/// DexHandRetargeter and DexBiManualRetargeter (dex_hand_kinds.cc).
void RegisterDexHandKinds(NodeRegistry& registry);

}  // namespace tb::pipeline::internal
