#include "retarget/pipeline/node_registry.h"

#include <utility>

#include "retarget/core/error.h"
#include "retarget/graph/standard_groups.h"
#include "retarget/pipeline/builtin_kinds.h"
#include "retarget/nodes/joint_state_retargeter.h"
#include "retarget/nodes/joint_state_source.h"
#include "retarget/nodes/joint_lead_compensator.h"
#include "retarget/nodes/rate_limiters.h"
#include "retarget/nodes/tensor_reorderer.h"
#include "retarget/nodes/value_input.h"

// ConfigReader is defined in config_reader.cc, next to the YAML it reads.

namespace tb::pipeline {
namespace {

using retarget::Node;

std::map<std::string, double> ToMap(const std::optional<std::vector<std::pair<std::string, double>>>& entries) {
  std::map<std::string, double> out;
  if (entries) out.insert(entries->begin(), entries->end());  // the reader already rejected repeated keys
  return out;
}

std::unique_ptr<Node> MakeJointStateSource(const std::string& id, ConfigReader& config) {
  config.ExpectKeys({"collection_id", "joint_names"});
  retarget::JointStateSourceConfig source;
  source.collection_id = config.GetString("collection_id");
  source.joint_names = config.GetStringList("joint_names");
  return std::make_unique<retarget::JointStateSource>(id, std::move(source));
}

std::unique_ptr<Node> MakeJointStateRetargeter(const std::string& id, ConfigReader& config) {
  config.ExpectKeys({"mode", "device_joints", "target_joints", "joint_map", "scale", "offset", "sign", "urdf_path",
                     "ee_link", "gripper_joint", "gripper_open", "gripper_close", "clutch"});
  const std::string mode = config.GetChoice("mode", {"joint", "ee_pose"});
  retarget::JointStateRetargeterConfig retargeter;
  retargeter.device_joints = config.GetStringList("device_joints");
  retargeter.target_joints = config.GetOptionalStringList("target_joints").value_or(std::vector<std::string>{});
  retargeter.joint_map =
      config.GetOptionalStringMap("joint_map").value_or(std::vector<std::pair<std::string, std::string>>{});
  retargeter.scale = ToMap(config.GetOptionalDoubleMap("scale"));
  retargeter.offset = ToMap(config.GetOptionalDoubleMap("offset"));
  retargeter.sign = ToMap(config.GetOptionalDoubleMap("sign"));
  retargeter.urdf_path = config.GetOptionalPath("urdf_path");
  retargeter.ee_link = config.GetOptionalString("ee_link");
  if (std::optional<std::string> gripper = config.GetOptionalString("gripper_joint")) {
    retargeter.gripper_joint = std::move(*gripper);
  }
  retargeter.gripper_open = config.GetOptionalDouble("gripper_open");
  retargeter.gripper_close = config.GetOptionalDouble("gripper_close");
  retargeter.clutch = config.GetOptionalBool("clutch").value_or(false);
  // The constructor checks the combination (and, for ee_pose, what that mode needs); its message gets the node's
  // location from the loader.
  return std::make_unique<retarget::JointStateRetargeter>(id, retarget::ParseJointStateRetargeterMode(mode),
                                                          std::move(retargeter));
}

std::unique_ptr<Node> MakeTensorReorderer(const std::string& id, ConfigReader& config) {
  config.ExpectKeys({"inputs", "output_order"});
  retarget::TensorReordererConfig reorderer;
  for (ConfigReader& input : config.GetObjectList("inputs")) {
    input.ExpectKeys({"name", "type", "elements"});
    retarget::TensorReordererInput entry;
    entry.name = input.GetString("name");
    entry.type = retarget::ParseTensorReordererInputType(
        input.GetOptionalChoice("type", {"scalar", "array"}).value_or("scalar"));
    entry.elements = input.GetStringList("elements");
    reorderer.inputs.push_back(std::move(entry));
  }
  reorderer.output_order = config.GetStringList("output_order");
  return std::make_unique<retarget::TensorReorderer>(id, std::move(reorderer));
}

std::unique_ptr<Node> MakeValueInput(const std::string& id, ConfigReader& config) {
  config.ExpectKeys({"type", "joints", "optional"});
  const bool optional = config.GetOptionalBool("optional").value_or(false);
  const bool has_type = config.Has("type");
  const bool has_joints = config.Has("joints");
  if (has_type == has_joints) {
    config.Fail(has_type ? "give either config key 'type' (a standard group) or 'joints' (a list of names), not both"
                         : "config key 'type' (a standard group) or 'joints' (a list of names) is missing");
  }
  if (has_joints) {
    return std::make_unique<retarget::ValueInput>(
        id, retarget::GroupType::NamedScalars("joints", config.GetStringList("joints")), optional);
  }
  const std::string type = config.GetString("type");
  std::optional<retarget::GroupType> group = retarget::StandardGroupByName(type);
  if (!group) {
    config.Fail("type", tb::internal::Concat("unknown group '", type, "'; expected one of ",
                                         FormatNameList(retarget::StandardGroupNames())));
  }
  return std::make_unique<retarget::ValueInput>(id, std::move(*group), optional);
}

// The settings both rate limiters share. `max_consecutive_rejections: 0` stands for upstream's None: anomalous
// frames are refused for ever (the C++ config's std::nullopt).
retarget::RateLimiterConfig ReadCommonRateLimits(ConfigReader& config) {
  retarget::RateLimiterConfig limits;
  limits.nominal_dt = config.GetOptionalDouble("nominal_dt").value_or(limits.nominal_dt);
  limits.max_dt = config.GetOptionalDouble("max_dt").value_or(limits.max_dt);
  limits.min_dt = config.GetOptionalDouble("min_dt").value_or(limits.min_dt);
  if (std::optional<double> cap = config.GetOptionalDouble("max_consecutive_rejections")) {
    TB_THROW_UNLESS(*cap >= 0 && *cap <= 1e9 && *cap == static_cast<double>(static_cast<int>(*cap)),
                    "config key 'max_consecutive_rejections': expected a whole number >= 0 (0: refuse for ever), got ",
                    *cap);
    limits.max_consecutive_rejections =
        *cap == 0 ? std::nullopt : std::optional<int>(static_cast<int>(*cap));
  }
  return limits;
}

std::unique_ptr<Node> MakeEePoseRateLimiter(const std::string& id, ConfigReader& config) {
  config.ExpectKeys({"max_linear_velocity", "max_angular_velocity", "nominal_dt", "max_dt", "min_dt",
                     "reject_linear_velocity", "reject_angular_velocity", "max_consecutive_rejections"});
  retarget::RateLimiterConfig limits = ReadCommonRateLimits(config);
  limits.max_linear_velocity = config.GetOptionalDouble("max_linear_velocity").value_or(limits.max_linear_velocity);
  limits.max_angular_velocity = config.GetOptionalDouble("max_angular_velocity").value_or(limits.max_angular_velocity);
  limits.reject_linear_velocity = config.GetOptionalDouble("reject_linear_velocity");
  limits.reject_angular_velocity = config.GetOptionalDouble("reject_angular_velocity");
  return std::make_unique<retarget::EePoseRateLimiter>(id, std::move(limits));
}

std::unique_ptr<Node> MakeJointLeadCompensator(const std::string& id, ConfigReader& config) {
  config.ExpectKeys({"joint_names", "lead_s", "velocity_cutoff_hz", "max_hold_s"});
  std::vector<std::string> joint_names = config.GetStringList("joint_names");
  retarget::JointLeadCompensatorConfig settings;
  settings.lead_s = config.GetOptionalDouble("lead_s").value_or(settings.lead_s);
  settings.velocity_cutoff_hz = config.GetOptionalDouble("velocity_cutoff_hz").value_or(settings.velocity_cutoff_hz);
  settings.max_hold_s = config.GetOptionalDouble("max_hold_s").value_or(settings.max_hold_s);
  return std::make_unique<retarget::JointLeadCompensator>(id, std::move(joint_names), settings);
}

std::unique_ptr<Node> MakeJointRateLimiter(const std::string& id, ConfigReader& config) {
  config.ExpectKeys({"joint_names", "max_joint_velocity", "joint_velocity_overrides", "nominal_dt", "max_dt", "min_dt",
                     "reject_joint_velocity", "max_consecutive_rejections"});
  std::vector<std::string> joint_names = config.GetStringList("joint_names");
  retarget::RateLimiterConfig limits = ReadCommonRateLimits(config);
  limits.max_joint_velocity = config.GetOptionalDouble("max_joint_velocity").value_or(limits.max_joint_velocity);
  limits.joint_velocity_overrides = ToMap(config.GetOptionalDoubleMap("joint_velocity_overrides"));
  limits.reject_joint_velocity = config.GetOptionalDouble("reject_joint_velocity");
  return std::make_unique<retarget::JointRateLimiter>(id, std::move(joint_names), std::move(limits));
}

}  // namespace

NodeRegistry& NodeRegistry::Global() {
  static NodeRegistry* const registry = [] {
    auto* made = new NodeRegistry();  // never destroyed: factories may be looked up during static destruction
    RegisterBuiltInKinds(*made);
    return made;
  }();
  return *registry;
}

void NodeRegistry::Register(std::string kind, NodeFactory factory) {
  TB_THROW_UNLESS(!kind.empty(), "NodeRegistry::Register(): the kind is empty");
  TB_THROW_UNLESS(static_cast<bool>(factory), "NodeRegistry::Register(): kind '", kind, "' has an empty factory");
  TB_THROW_UNLESS(factories_.find(kind) == factories_.end(), "NodeRegistry::Register(): kind '", kind,
                  "' is already registered");
  factories_.emplace(std::move(kind), std::move(factory));
}

const NodeFactory* NodeRegistry::Find(std::string_view kind) const {
  auto it = factories_.find(kind);
  return it == factories_.end() ? nullptr : &it->second;
}

std::vector<std::string> NodeRegistry::Kinds() const {
  std::vector<std::string> kinds;
  kinds.reserve(factories_.size());
  for (const auto& entry : factories_) kinds.push_back(entry.first);
  return kinds;
}

void RegisterBuiltInKinds(NodeRegistry& registry) {
  registry.Register(std::string(retarget::JointStateSource::kKind), &MakeJointStateSource);
  registry.Register(std::string(retarget::JointStateRetargeter::kKind), &MakeJointStateRetargeter);
  registry.Register(std::string(retarget::TensorReorderer::kKind), &MakeTensorReorderer);
  registry.Register(std::string(retarget::ValueInput::kKind), &MakeValueInput);
  registry.Register(std::string(retarget::EePoseRateLimiter::kKind), &MakeEePoseRateLimiter);
  registry.Register(std::string(retarget::JointRateLimiter::kKind), &MakeJointRateLimiter);
  registry.Register(std::string(retarget::JointLeadCompensator::kKind), &MakeJointLeadCompensator);
  internal::RegisterXrPoseKinds(registry);
  internal::RegisterXrCommandKinds(registry);
  internal::RegisterDexHandKinds(registry);
}

}  // namespace tb::pipeline
