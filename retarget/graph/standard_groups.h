#pragma once

// The standard group types of Isaac Teleop (NVIDIA/IsaacTeleop@eb2cbd57:
// src/python/isaacteleop/retargeting_engine/tensor_types/standard_types.py). Slot names, order, dtypes and shapes
// are exactly upstream's, so pipelines built for it connect the same way here.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "retarget/graph/tensor_types.h"

namespace tb::retarget {

inline constexpr std::size_t kNumHandJoints = 26;  ///< OpenXR XR_HAND_JOINT_* count
inline constexpr std::size_t kNumBodyJoints = 24;  ///< XR_BD body joints

/// "hand": positions (26,3) f32, orientations (26,4) f32 xyzw, radii (26,) f32, valid (26,) uint8.
GroupType HandInput();
/// "head": position (3,) f32, orientation (4,) f32 xyzw, is_valid bool, is_tracked bool.
GroupType HeadInput();
/// "controller": the 14 slots in upstream order (squeeze, slot 12, comes before trigger, slot 13).
GroupType ControllerInput();
/// "body": positions (24,3) f32, orientations (24,4) f32, valid (24,) uint8.
GroupType FullBodyInput();
/// "transform": one (4,4) float32 matrix, row-major.
GroupType TransformMatrix();
/// "generic_3axis_pedal": left_pedal, right_pedal, rudder floats.
GroupType Generic3AxisPedalInput();
/// A named scalar group of robot hand (or any) joints: one float per name, names checked at connect time.
GroupType RobotHandJoints(std::string name, const std::vector<std::string>& joint_names);

/// Slot indices (upstream's *Index enums: the slot name with its prefix stripped, upper-cased).
enum HandInputIndex : std::size_t { kHandJointPositions, kHandJointOrientations, kHandJointRadii, kHandJointValid };
enum HeadInputIndex : std::size_t { kHeadPosition, kHeadOrientation, kHeadIsValid, kHeadIsTracked };
enum ControllerInputIndex : std::size_t {
  kControllerGripPosition,
  kControllerGripOrientation,
  kControllerGripIsValid,
  kControllerAimPosition,
  kControllerAimOrientation,
  kControllerAimIsValid,
  kControllerPrimaryClick,
  kControllerSecondaryClick,
  kControllerThumbstickX,
  kControllerThumbstickY,
  kControllerThumbstickClick,
  kControllerMenuClick,
  kControllerSqueezeValue,
  kControllerTriggerValue,
};
enum FullBodyInputIndex : std::size_t { kBodyJointPositions, kBodyJointOrientations, kBodyJointValid };
enum Generic3AxisPedalInputIndex : std::size_t { kPedalLeftPedal, kPedalRightPedal, kPedalRudder };

/// OpenXR hand joints, XR_HAND_JOINT_* order.
enum class HandJoint : std::size_t {
  kPalm, kWrist,
  kThumbMetacarpal, kThumbProximal, kThumbDistal, kThumbTip,
  kIndexMetacarpal, kIndexProximal, kIndexIntermediate, kIndexDistal, kIndexTip,
  kMiddleMetacarpal, kMiddleProximal, kMiddleIntermediate, kMiddleDistal, kMiddleTip,
  kRingMetacarpal, kRingProximal, kRingIntermediate, kRingDistal, kRingTip,
  kLittleMetacarpal, kLittleProximal, kLittleIntermediate, kLittleDistal, kLittleTip,
};

/// The standard group called `name` ("HandInput", "HeadInput", "ControllerInput", "FullBodyInput",
/// "TransformMatrix", "Generic3AxisPedalInput"), or std::nullopt.
std::optional<GroupType> StandardGroupByName(std::string_view name);
/// The names StandardGroupByName accepts, for error messages.
std::vector<std::string> StandardGroupNames();

}  // namespace tb::retarget
