// Pipeline-file kinds of the dexterous-hand retargeters (retarget/nodes/dex_hand_retargeter.h). Config keys are
// upstream's DexHandRetargeterConfig fields and DexBiManualRetargeter's documented arguments:
//
//   DexHandRetargeter       hand_retargeting_config: path (required; relative to the pipeline file);
//                           hand_urdf: path (default: the YAML's urdf_path, relative to the YAML);
//                           hand_joint_names: [string] (default: the hand's dofs in dex-retargeting's order);
//                           handtracking_to_baselink_frame_transform: 3x3, three rows or nine numbers (identity);
//                           hand_side: left | right, any case (default left);
//                           parameter_config_path: a parameter file loaded at start-up when it exists
//   DexBiManualRetargeter   left_config, right_config: mappings with the keys above (their hand_side is ignored;
//                           no parameter_config_path); target_joint_names: [string] (required);
//                           parameter_config_path (the parameters are left.<name> and right.<name>)

#include <array>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "retarget/nodes/dex_hand_retargeter.h"
#include "retarget/pipeline/builtin_kinds.h"
#include "retarget/pipeline/parameter_file.h"

namespace tb::pipeline::internal {
namespace {

using retarget::Node;

std::string RequiredPath(ConfigReader& config, std::string_view key) {
  if (!config.Has(key)) config.GetString(key);  // throws the located "missing" message
  return *config.GetOptionalPath(key);
}

retarget::DexHandRetargeterConfig ReadHandConfig(ConfigReader& config, bool with_side) {
  retarget::DexHandRetargeterConfig hand;
  hand.hand_retargeting_config = RequiredPath(config, "hand_retargeting_config");
  hand.hand_urdf = config.GetOptionalPath("hand_urdf").value_or("");
  hand.hand_joint_names = config.GetOptionalStringList("hand_joint_names");
  if (std::optional<std::vector<double>> t =
          config.GetOptionalDoubleMatrix("handtracking_to_baselink_frame_transform", 3, 3)) {
    std::copy(t->begin(), t->end(), hand.handtracking_to_baselink_frame_transform.begin());
  }
  // Any case, as upstream (it lower-cases); the constructor refuses anything but left and right.
  if (with_side) hand.hand_side = config.GetOptionalString("hand_side").value_or(hand.hand_side);
  return hand;
}

void LoadParameters(ConfigReader& config, Node& node) {
  // Upstream's ParameterState(config_file=...) starts from the saved values when the file exists; they are
  // validated here (all-or-nothing) and take effect at the first frame, like any parameter change.
  const std::optional<std::string> parameters = config.GetOptionalPath("parameter_config_path");
  if (parameters && std::filesystem::exists(*parameters)) LoadParameterFile(*node.parameter_state(), *parameters);
}

std::unique_ptr<Node> MakeDexHandRetargeter(const std::string& id, ConfigReader& config) {
  config.ExpectKeys({"hand_retargeting_config", "hand_urdf", "hand_joint_names",
                     "handtracking_to_baselink_frame_transform", "hand_side", "parameter_config_path"});
  auto node = std::make_unique<retarget::DexHandRetargeter>(id, ReadHandConfig(config, /*with_side=*/true));
  LoadParameters(config, *node);
  return node;
}

std::unique_ptr<Node> MakeDexBiManualRetargeter(const std::string& id, ConfigReader& config) {
  config.ExpectKeys({"left_config", "right_config", "target_joint_names", "parameter_config_path"});
  const auto read_side = [](ConfigReader side) {
    // hand_side is accepted (a DexHandRetargeter config copied in) and ignored: the wrapper sets each side.
    side.ExpectKeys({"hand_retargeting_config", "hand_urdf", "hand_joint_names",
                     "handtracking_to_baselink_frame_transform", "hand_side"});
    return ReadHandConfig(side, /*with_side=*/false);
  };
  retarget::DexHandRetargeterConfig left = read_side(config.GetObject("left_config"));
  retarget::DexHandRetargeterConfig right = read_side(config.GetObject("right_config"));
  std::vector<std::string> targets = config.GetStringList("target_joint_names");
  auto node = std::make_unique<retarget::DexBiManualRetargeter>(id, std::move(left), std::move(right),
                                                                std::move(targets));
  LoadParameters(config, *node);
  return node;
}

}  // namespace

void RegisterDexHandKinds(NodeRegistry& registry) {
  registry.Register(std::string(retarget::DexHandRetargeter::kKind), &MakeDexHandRetargeter);
  registry.Register(std::string(retarget::DexBiManualRetargeter::kKind), &MakeDexBiManualRetargeter);
}

}  // namespace tb::pipeline::internal
