// The pipeline-file kinds of the XR command retargeters. Config keys are upstream's config field names; every
// key is optional unless marked required, and its default is upstream's.
//
//   GripperRetargeter                  hand_side: left | right (default right); gripper_close_meters (0.03),
//                                      gripper_open_meters (0.05), controller_threshold (0.5): number
//   TriHandMotionControllerRetargeter  hand_joint_names: [string] (required, at most 7);
//                                      controller_side: string, left or right in any case (default left)
//   TriHandBiManualMotionControllerRetargeter
//                                      left_hand_joint_names, right_hand_joint_names: [string] (required; the two
//                                      configs' hand_joint_names, whose sides are always left and right);
//                                      target_joint_names: [string] (required; each in one of the two lists)
//   LocomotionFixedRootCmdRetargeter   hip_height (0.72): number
//   LocomotionRootCmdRetargeter        initial_hip_height (0.72), movement_scale (0.5), rotation_scale (0.35),
//                                      dt (1/60): number
//   FootPedalRootCmdRetargeter         max_linear_vel_mps (1.0), max_angular_vel_radps (1.0), min_squat_pos (0.4),
//                                      max_squat_pos (0.72), deadzone_threshold (0.05), yaw_rudder_threshold (0.1),
//                                      strafe_rudder_threshold (0.2), strafe_pedal_pressed_threshold (0.1): number;
//                                      mode: horizontal | vertical (default horizontal; upstream takes any other
//                                      string as horizontal, a file may not)
//   SO101GripperRetargeter             input_device: string, the input's name (default controller_right)

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "retarget/nodes/gripper_retargeter.h"
#include "retarget/nodes/locomotion_retargeters.h"
#include "retarget/nodes/so101_gripper_retargeter.h"
#include "retarget/nodes/trihand_retargeter.h"
#include "retarget/pipeline/builtin_kinds.h"

namespace tb::pipeline {
namespace {

using retarget::Node;

// Reads an optional number into `field`, which holds its default.
void ReadDouble(ConfigReader& config, std::string_view key, double& field) {
  field = config.GetOptionalDouble(key).value_or(field);
}

std::unique_ptr<Node> MakeGripperRetargeter(const std::string& id, ConfigReader& config) {
  config.ExpectKeys({"hand_side", "gripper_close_meters", "gripper_open_meters", "controller_threshold"});
  retarget::GripperRetargeterConfig settings;
  settings.hand_side = config.GetOptionalChoice("hand_side", {"left", "right"}).value_or(settings.hand_side);
  ReadDouble(config, "gripper_close_meters", settings.gripper_close_meters);
  ReadDouble(config, "gripper_open_meters", settings.gripper_open_meters);
  ReadDouble(config, "controller_threshold", settings.controller_threshold);
  return std::make_unique<retarget::GripperRetargeter>(id, std::move(settings));
}

std::unique_ptr<Node> MakeTriHandRetargeter(const std::string& id, ConfigReader& config) {
  config.ExpectKeys({"hand_joint_names", "controller_side"});
  retarget::TriHandMotionControllerConfig settings;
  settings.hand_joint_names = config.GetStringList("hand_joint_names");
  // Any case, as upstream (it lower-cases); the constructor refuses anything but left and right.
  settings.controller_side = config.GetOptionalString("controller_side").value_or(settings.controller_side);
  return std::make_unique<retarget::TriHandMotionControllerRetargeter>(id, std::move(settings));
}

std::unique_ptr<Node> MakeTriHandBiManualRetargeter(const std::string& id, ConfigReader& config) {
  config.ExpectKeys({"left_hand_joint_names", "right_hand_joint_names", "target_joint_names"});
  retarget::TriHandMotionControllerConfig left{.hand_joint_names = config.GetStringList("left_hand_joint_names")};
  retarget::TriHandMotionControllerConfig right{.hand_joint_names = config.GetStringList("right_hand_joint_names")};
  std::vector<std::string> targets = config.GetStringList("target_joint_names");
  return std::make_unique<retarget::TriHandBiManualMotionControllerRetargeter>(id, std::move(left), std::move(right),
                                                                               std::move(targets));
}

std::unique_ptr<Node> MakeLocomotionFixedRootCmdRetargeter(const std::string& id, ConfigReader& config) {
  config.ExpectKeys({"hip_height"});
  retarget::LocomotionFixedRootCmdRetargeterConfig settings;
  ReadDouble(config, "hip_height", settings.hip_height);
  return std::make_unique<retarget::LocomotionFixedRootCmdRetargeter>(id, settings);
}

std::unique_ptr<Node> MakeLocomotionRootCmdRetargeter(const std::string& id, ConfigReader& config) {
  config.ExpectKeys({"initial_hip_height", "movement_scale", "rotation_scale", "dt"});
  retarget::LocomotionRootCmdRetargeterConfig settings;
  ReadDouble(config, "initial_hip_height", settings.initial_hip_height);
  ReadDouble(config, "movement_scale", settings.movement_scale);
  ReadDouble(config, "rotation_scale", settings.rotation_scale);
  ReadDouble(config, "dt", settings.dt);
  return std::make_unique<retarget::LocomotionRootCmdRetargeter>(id, settings);
}

std::unique_ptr<Node> MakeFootPedalRootCmdRetargeter(const std::string& id, ConfigReader& config) {
  config.ExpectKeys({"max_linear_vel_mps", "max_angular_vel_radps", "min_squat_pos", "max_squat_pos",
                     "deadzone_threshold", "yaw_rudder_threshold", "strafe_rudder_threshold",
                     "strafe_pedal_pressed_threshold", "mode"});
  retarget::FootPedalRootCmdRetargeterConfig settings;
  ReadDouble(config, "max_linear_vel_mps", settings.max_linear_vel_mps);
  ReadDouble(config, "max_angular_vel_radps", settings.max_angular_vel_radps);
  ReadDouble(config, "min_squat_pos", settings.min_squat_pos);
  ReadDouble(config, "max_squat_pos", settings.max_squat_pos);
  ReadDouble(config, "deadzone_threshold", settings.deadzone_threshold);
  ReadDouble(config, "yaw_rudder_threshold", settings.yaw_rudder_threshold);
  ReadDouble(config, "strafe_rudder_threshold", settings.strafe_rudder_threshold);
  ReadDouble(config, "strafe_pedal_pressed_threshold", settings.strafe_pedal_pressed_threshold);
  if (std::optional<std::string> mode = config.GetOptionalChoice("mode", {"horizontal", "vertical"})) {
    settings.mode = *retarget::ParseFootPedalMode(*mode);  // one of the two choices
  }
  return std::make_unique<retarget::FootPedalRootCmdRetargeter>(id, settings);
}

std::unique_ptr<Node> MakeSo101GripperRetargeter(const std::string& id, ConfigReader& config) {
  config.ExpectKeys({"input_device"});
  std::string input_device = config.GetOptionalString("input_device")
                                 .value_or(std::string(retarget::SO101GripperRetargeter::kDefaultInputDevice));
  return std::make_unique<retarget::SO101GripperRetargeter>(id, std::move(input_device));
}

}  // namespace

namespace internal {

void RegisterXrCommandKinds(NodeRegistry& registry) {
  registry.Register(std::string(retarget::GripperRetargeter::kKind), &MakeGripperRetargeter);
  registry.Register(std::string(retarget::TriHandMotionControllerRetargeter::kKind), &MakeTriHandRetargeter);
  registry.Register(std::string(retarget::TriHandBiManualMotionControllerRetargeter::kKind),
                    &MakeTriHandBiManualRetargeter);
  registry.Register(std::string(retarget::LocomotionFixedRootCmdRetargeter::kKind),
                    &MakeLocomotionFixedRootCmdRetargeter);
  registry.Register(std::string(retarget::LocomotionRootCmdRetargeter::kKind), &MakeLocomotionRootCmdRetargeter);
  registry.Register(std::string(retarget::FootPedalRootCmdRetargeter::kKind), &MakeFootPedalRootCmdRetargeter);
  registry.Register(std::string(retarget::SO101GripperRetargeter::kKind), &MakeSo101GripperRetargeter);
}

}  // namespace internal
}  // namespace tb::pipeline
