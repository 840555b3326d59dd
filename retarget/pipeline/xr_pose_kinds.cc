// Pipeline-file kinds of the XR sources and transforms, the Se3 retargeters and the SO-101 clutch. Config keys are
// upstream's constructor arguments and config-dataclass fields, with upstream's defaults:
//
//   HeadSource, HandsSource, ControllersSource, FullBodySource    no config
//   Generic3AxisPedalSource    collection_id (default generic_3axis_pedal)
//   HandTransform, ControllerTransform, HeadTransform              no config
//   Se3AbsRetargeter           input_device (default hand_right), zero_out_xy_rotation (true), use_wrist_rotation
//                              (false), use_wrist_position (true), target_offset_x/y/z (0 m),
//                              target_offset_roll (90 deg), target_offset_pitch/yaw (0 deg),
//                              parameter_config_path (a parameter file loaded at start-up when it exists)
//   Se3RelRetargeter           input_device, zero_out_xy_rotation, use_wrist_rotation, use_wrist_position as Abs;
//                              delta_pos_scale_factor, delta_rot_scale_factor (10), alpha_pos, alpha_rot (0.5)
//   SO101ClutchRetargeter      home_base_T_ee (4x4, default identity), input_device (controller_right),
//                              controller_pose (grip | aim, default grip), position_scale (1), squeeze_threshold (0.5)

#include <filesystem>
#include <memory>
#include <span>

#include "retarget/core/error.h"
#include "retarget/nodes/rotations.h"
#include "retarget/nodes/se3_retargeters.h"
#include "retarget/nodes/so101_clutch_retargeter.h"
#include "retarget/nodes/xr_sources.h"
#include "retarget/pipeline/builtin_kinds.h"
#include "retarget/pipeline/parameter_file.h"

namespace tb::pipeline::internal {
namespace {

using retarget::Node;

template <typename SourceT>
NodeFactory NoConfig() {
  return [](const std::string& id, ConfigReader& config) -> std::unique_ptr<Node> {
    config.ExpectKeys({});
    return std::make_unique<SourceT>(id);
  };
}

NodeFactory Transform(retarget::XrTransformKind kind) {
  return [kind](const std::string& id, ConfigReader& config) -> std::unique_ptr<Node> {
    config.ExpectKeys({});
    return std::make_unique<retarget::XrTransform>(id, kind);
  };
}

std::unique_ptr<Node> MakePedalSource(const std::string& id, ConfigReader& config) {
  config.ExpectKeys({"collection_id"});
  return std::make_unique<retarget::Generic3AxisPedalSource>(
      id, config.GetOptionalString("collection_id").value_or("generic_3axis_pedal"));
}

// The fields both Se3 retargeters read.
retarget::Se3RetargeterConfig ReadSe3Common(ConfigReader& config) {
  retarget::Se3RetargeterConfig se3;
  se3.input_device = config.GetOptionalChoice("input_device",
                                              {"hand_left", "hand_right", "controller_left", "controller_right"})
                         .value_or(se3.input_device);
  se3.zero_out_xy_rotation = config.GetOptionalBool("zero_out_xy_rotation").value_or(se3.zero_out_xy_rotation);
  se3.use_wrist_rotation = config.GetOptionalBool("use_wrist_rotation").value_or(se3.use_wrist_rotation);
  se3.use_wrist_position = config.GetOptionalBool("use_wrist_position").value_or(se3.use_wrist_position);
  return se3;
}

std::unique_ptr<Node> MakeSe3Abs(const std::string& id, ConfigReader& config) {
  config.ExpectKeys({"input_device", "zero_out_xy_rotation", "use_wrist_rotation", "use_wrist_position",
                     "target_offset_x", "target_offset_y", "target_offset_z", "target_offset_roll",
                     "target_offset_pitch", "target_offset_yaw", "parameter_config_path"});
  retarget::Se3RetargeterConfig se3 = ReadSe3Common(config);
  se3.target_offset_x = config.GetOptionalDouble("target_offset_x").value_or(se3.target_offset_x);
  se3.target_offset_y = config.GetOptionalDouble("target_offset_y").value_or(se3.target_offset_y);
  se3.target_offset_z = config.GetOptionalDouble("target_offset_z").value_or(se3.target_offset_z);
  se3.target_offset_roll = config.GetOptionalDouble("target_offset_roll").value_or(se3.target_offset_roll);
  se3.target_offset_pitch = config.GetOptionalDouble("target_offset_pitch").value_or(se3.target_offset_pitch);
  se3.target_offset_yaw = config.GetOptionalDouble("target_offset_yaw").value_or(se3.target_offset_yaw);
  const std::optional<std::string> parameters = config.GetOptionalPath("parameter_config_path");
  auto node = std::make_unique<retarget::Se3AbsRetargeter>(std::move(se3), id);
  // Upstream's ParameterState(config_file=...) starts from the saved values when the file exists; they are
  // validated here (all-or-nothing) and take effect at the first frame, like any parameter change.
  if (parameters && std::filesystem::exists(*parameters)) LoadParameterFile(*node->parameter_state(), *parameters);
  return node;
}

std::unique_ptr<Node> MakeSe3Rel(const std::string& id, ConfigReader& config) {
  config.ExpectKeys({"input_device", "zero_out_xy_rotation", "use_wrist_rotation", "use_wrist_position",
                     "delta_pos_scale_factor", "delta_rot_scale_factor", "alpha_pos", "alpha_rot"});
  retarget::Se3RetargeterConfig se3 = ReadSe3Common(config);
  se3.delta_pos_scale_factor = config.GetOptionalDouble("delta_pos_scale_factor").value_or(se3.delta_pos_scale_factor);
  se3.delta_rot_scale_factor = config.GetOptionalDouble("delta_rot_scale_factor").value_or(se3.delta_rot_scale_factor);
  se3.alpha_pos = config.GetOptionalDouble("alpha_pos").value_or(se3.alpha_pos);
  se3.alpha_rot = config.GetOptionalDouble("alpha_rot").value_or(se3.alpha_rot);
  return std::make_unique<retarget::Se3RelRetargeter>(std::move(se3), id);
}

std::unique_ptr<Node> MakeClutch(const std::string& id, ConfigReader& config) {
  config.ExpectKeys({"home_base_T_ee", "input_device", "controller_pose", "position_scale", "squeeze_threshold"});
  retarget::SO101ClutchConfig clutch;
  if (std::optional<std::vector<double>> home = config.GetOptionalDoubleMatrix("home_base_T_ee", 4, 4)) {
    clutch.home_base_T_ee = retarget::ReadTransform(std::span<const double>(*home));
  }
  clutch.input_device = config.GetOptionalChoice("input_device", {"controller_left", "controller_right"})
                            .value_or(clutch.input_device);
  clutch.controller_pose =
      retarget::ParseControllerPose(config.GetOptionalChoice("controller_pose", {"grip", "aim"}).value_or("grip"));
  clutch.position_scale = config.GetOptionalDouble("position_scale").value_or(clutch.position_scale);
  clutch.squeeze_threshold = config.GetOptionalDouble("squeeze_threshold").value_or(clutch.squeeze_threshold);
  return std::make_unique<retarget::SO101ClutchRetargeter>(id, std::move(clutch));
}

}  // namespace

void RegisterXrPoseKinds(NodeRegistry& registry) {
  using namespace retarget;  // NOLINT: the kinds' names only
  registry.Register(std::string(HeadSource::kKind), NoConfig<HeadSource>());
  registry.Register(std::string(HandsSource::kKind), NoConfig<HandsSource>());
  registry.Register(std::string(ControllersSource::kKind), NoConfig<ControllersSource>());
  registry.Register(std::string(FullBodySource::kKind), NoConfig<FullBodySource>());
  registry.Register(std::string(Generic3AxisPedalSource::kKind), &MakePedalSource);
  registry.Register(std::string(XrTransform::kHandKind), Transform(XrTransformKind::kHands));
  registry.Register(std::string(XrTransform::kControllerKind), Transform(XrTransformKind::kControllers));
  registry.Register(std::string(XrTransform::kHeadKind), Transform(XrTransformKind::kHead));
  registry.Register(std::string(Se3AbsRetargeter::kKind), &MakeSe3Abs);
  registry.Register(std::string(Se3RelRetargeter::kKind), &MakeSe3Rel);
  registry.Register(std::string(SO101ClutchRetargeter::kKind), &MakeClutch);
}

}  // namespace tb::pipeline::internal
