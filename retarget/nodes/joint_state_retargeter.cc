#include "retarget/nodes/joint_state_retargeter.h"

#include <algorithm>
#include <utility>

#include "retarget/core/error.h"

namespace tb::retarget {
namespace {

bool Contains(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

std::size_t IndexIn(const std::vector<std::string>& names, const std::string& name) {
  return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
}

void RequireUnique(const std::vector<std::string>& names, const std::string& node, const char* field) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      TB_THROW_UNLESS(names[i] != names[j], "JointStateRetargeter(): node '", node, "': joint '", names[i],
                      "' is listed twice in ", field);
    }
  }
}

// scale/offset/sign keys must name targets: a typo would otherwise leave a joint silently unscaled.
void RequireTargetKeys(const std::map<std::string, double>& coefficients, const std::vector<std::string>& targets,
                       const std::string& node, const char* field) {
  for (const auto& [target, value] : coefficients) {
    TB_THROW_UNLESS(Contains(targets, target), "JointStateRetargeter(): node '", node, "': ", field, " names '",
                    target, "', which is not a target joint; the targets are ", FormatNameList(targets));
  }
}

double ValueOr(const std::map<std::string, double>& values, const std::string& key, double fallback) {
  auto it = values.find(key);
  return it == values.end() ? fallback : it->second;
}

}  // namespace

JointStateRetargeterMode ParseJointStateRetargeterMode(std::string_view mode) {
  if (mode == "joint") return JointStateRetargeterMode::kJoint;
  if (mode == "ee_pose") return JointStateRetargeterMode::kEePose;
  TB_THROW("JointStateRetargeter: mode must be 'joint' or 'ee_pose', got '", mode, "'");
}

JointStateRetargeter::JointStateRetargeter(std::string name, JointStateRetargeterMode mode,
                                           JointStateRetargeterConfig config)
    : Node(std::move(name)), mode_(mode), device_joints_(std::move(config.device_joints)) {
  const std::string& node = this->name();
  TB_THROW_UNLESS(mode_ == JointStateRetargeterMode::kJoint, "JointStateRetargeter(): node '", node,
                  "': ee_pose mode needs URDF forward kinematics, which teleopbench does not have yet; use mode "
                  "'joint'");
  TB_THROW_UNLESS(!device_joints_.empty(), "JointStateRetargeter(): node '", node, "': device_joints is empty");
  RequireUnique(device_joints_, node, "device_joints");
  targets_ = config.target_joints.empty() ? device_joints_ : std::move(config.target_joints);
  RequireUnique(targets_, node, "target_joints");

  for (const auto& [device, target] : config.joint_map) {
    TB_THROW_UNLESS(Contains(device_joints_, device), "JointStateRetargeter(): node '", node, "': joint_map key '",
                    device, "' is not a device joint; the device joints are ", FormatNameList(device_joints_));
    TB_THROW_UNLESS(Contains(targets_, target), "JointStateRetargeter(): node '", node, "': joint_map maps '", device,
                    "' to '", target, "', which is not a target joint; the targets are ", FormatNameList(targets_));
  }
  RequireTargetKeys(config.scale, targets_, node, "scale");
  RequireTargetKeys(config.offset, targets_, node, "offset");
  RequireTargetKeys(config.sign, targets_, node, "sign");
  for (const auto& [target, sign] : config.sign) {
    TB_THROW_UNLESS(sign >= -1.0 && sign <= 1.0, "JointStateRetargeter(): node '", node, "': sign of '", target,
                    "' is ", sign, "; expected a value in [-1, 1] (use scale for magnitude)");
  }

  mappings_.reserve(targets_.size());
  for (const std::string& target : targets_) {
    // The first joint_map entry that maps to this target wins; otherwise the device joint of the same name.
    auto mapped = std::find_if(config.joint_map.begin(), config.joint_map.end(),
                               [&](const auto& entry) { return entry.second == target; });
    const std::string& device = mapped != config.joint_map.end() ? mapped->first : target;
    TB_THROW_UNLESS(Contains(device_joints_, device), "JointStateRetargeter(): node '", node, "': target joint '",
                    target, "' has no device joint: no joint_map entry maps to it and there is no device joint of "
                    "that name; the device joints are ", FormatNameList(device_joints_));
    mappings_.push_back(TargetMapping{IndexIn(device_joints_, device), ValueOr(config.scale, target, 1.0),
                                      ValueOr(config.offset, target, 0.0), ValueOr(config.sign, target, 1.0)});
  }
  last_targets_.assign(targets_.size(), 0.0);

  AddInput(std::string(kJointsInput), GroupType::NamedScalars("joints", device_joints_), /*optional=*/true);
  AddOutput(std::string(kJointTargetsOutput), GroupType::NamedScalars("joint_targets", targets_), /*optional=*/false);

  // Every affine coefficient is live-tunable. The sync functions write the node's own copy, which Compute reads.
  ParameterState& parameters = this->parameters();
  for (std::size_t t = 0; t < targets_.size(); ++t) {
    const std::string& target = targets_[t];
    parameters.Add(ParameterSpec::Float("scale." + target, "scale applied to '" + target + "'", mappings_[t].scale),
                   [this, t](const ParameterValue& v) { mappings_[t].scale = std::get<double>(v); });
    parameters.Add(
        ParameterSpec::Float("offset." + target, "offset added to '" + target + "' (rad or m)", mappings_[t].offset),
        [this, t](const ParameterValue& v) { mappings_[t].offset = std::get<double>(v); });
    parameters.Add(
        ParameterSpec::Float("sign." + target, "sign applied to '" + target + "' (+1 or -1)", mappings_[t].sign,
                             -1.0, 1.0),
        [this, t](const ParameterValue& v) { mappings_[t].sign = std::get<double>(v); });
  }
}

void JointStateRetargeter::Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) {
  if (context.reset) std::fill(last_targets_.begin(), last_targets_.end(), 0.0);
  const GroupBuffer& joints = inputs[0];
  if (joints.present()) {
    for (std::size_t t = 0; t < mappings_.size(); ++t) {
      const TargetMapping& m = mappings_[t];
      last_targets_[t] = m.offset + m.sign * m.scale * joints.float_at(m.device_index);
    }
  }
  GroupBuffer& targets = outputs[0];
  for (std::size_t t = 0; t < last_targets_.size(); ++t) targets.set_float(t, last_targets_[t]);
}

}  // namespace tb::retarget
