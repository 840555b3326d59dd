#include "retarget/graph/standard_groups.h"

#include <array>
#include <cstdint>
#include <utility>

namespace tb::retarget {
namespace {

constexpr auto kHandJoints = static_cast<std::int64_t>(kNumHandJoints);
constexpr auto kBodyJoints = static_cast<std::int64_t>(kNumBodyJoints);
constexpr std::int64_t kPositionDims = 3;
constexpr std::int64_t kQuaternionDims = 4;  // xyzw, scalar last, as everywhere in the engine
constexpr std::int64_t kMatrixRows = 4;

// Upstream publishes one float32 array per pose component; the validity flags are uint8 rather than bool because
// its NDArrayType has no bool dtype (a bool array fails DLPack extraction).
SlotType Vector3(std::string name) { return SlotType::Array(std::move(name), DType::kFloat32, {kPositionDims}); }
SlotType Quaternion(std::string name) { return SlotType::Array(std::move(name), DType::kFloat32, {kQuaternionDims}); }

using GroupFactory = GroupType (*)();

// The factory names (not the group names) are the lookup keys, since that is how upstream code refers to the types.
constexpr std::array<std::pair<std::string_view, GroupFactory>, 6> kStandardGroups{{
    {"HandInput", &HandInput},
    {"HeadInput", &HeadInput},
    {"ControllerInput", &ControllerInput},
    {"FullBodyInput", &FullBodyInput},
    {"TransformMatrix", &TransformMatrix},
    {"Generic3AxisPedalInput", &Generic3AxisPedalInput},
}};

}  // namespace

GroupType HandInput() {
  return GroupType("hand", {
                               SlotType::Array("hand_joint_positions", DType::kFloat32, {kHandJoints, kPositionDims}),
                               SlotType::Array("hand_joint_orientations", DType::kFloat32,
                                               {kHandJoints, kQuaternionDims}),
                               SlotType::Array("hand_joint_radii", DType::kFloat32, {kHandJoints}),
                               SlotType::Array("hand_joint_valid", DType::kUInt8, {kHandJoints}),
                           });
}

GroupType HeadInput() {
  return GroupType("head", {
                               Vector3("head_position"),
                               Quaternion("head_orientation"),
                               SlotType::Bool("head_is_valid"),
                               SlotType::Bool("head_is_tracked"),
                           });
}

GroupType ControllerInput() {
  // The buttons are Float slots like the analog axes, as upstream (not Bool).
  return GroupType("controller", {
                                     Vector3("controller_grip_position"),
                                     Quaternion("controller_grip_orientation"),
                                     SlotType::Bool("controller_grip_is_valid"),
                                     Vector3("controller_aim_position"),
                                     Quaternion("controller_aim_orientation"),
                                     SlotType::Bool("controller_aim_is_valid"),
                                     SlotType::Float("controller_primary_click"),
                                     SlotType::Float("controller_secondary_click"),
                                     SlotType::Float("controller_thumbstick_x"),
                                     SlotType::Float("controller_thumbstick_y"),
                                     SlotType::Float("controller_thumbstick_click"),
                                     SlotType::Float("controller_menu_click"),
                                     SlotType::Float("controller_squeeze_value"),
                                     SlotType::Float("controller_trigger_value"),
                                 });
}

GroupType FullBodyInput() {
  return GroupType("body", {
                               SlotType::Array("body_joint_positions", DType::kFloat32, {kBodyJoints, kPositionDims}),
                               SlotType::Array("body_joint_orientations", DType::kFloat32,
                                               {kBodyJoints, kQuaternionDims}),
                               SlotType::Array("body_joint_valid", DType::kUInt8, {kBodyJoints}),
                           });
}

GroupType TransformMatrix() {
  return GroupType("transform", {SlotType::Array("transform_matrix", DType::kFloat32, {kMatrixRows, kMatrixRows})});
}

GroupType Generic3AxisPedalInput() {
  return GroupType("generic_3axis_pedal", {
                                              SlotType::Float("pedal_left_pedal"),
                                              SlotType::Float("pedal_right_pedal"),
                                              SlotType::Float("pedal_rudder"),
                                          });
}

GroupType RobotHandJoints(std::string name, const std::vector<std::string>& joint_names) {
  // Named, unlike upstream's plain group: joint values are meaningless without their names, so a connection between
  // two joint lists in different orders must fail rather than silently swap joints.
  return GroupType::NamedScalars(std::move(name), joint_names);
}

std::optional<GroupType> StandardGroupByName(std::string_view name) {
  for (const auto& [known, factory] : kStandardGroups) {
    if (known == name) return factory();
  }
  return std::nullopt;
}

std::vector<std::string> StandardGroupNames() {
  std::vector<std::string> names;
  names.reserve(kStandardGroups.size());
  for (const auto& entry : kStandardGroups) names.emplace_back(entry.first);
  return names;
}

}  // namespace tb::retarget
