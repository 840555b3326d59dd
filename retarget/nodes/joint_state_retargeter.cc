#include "retarget/nodes/joint_state_retargeter.h"

#include <algorithm>
#include <span>
#include <utility>

#include "retarget/core/error.h"
#include "retarget/graph/parameter_state.h"
#include "retarget/graph/standard_groups.h"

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
    : Node(std::move(name)), mode_(mode), device_joints_(config.device_joints) {
  TB_THROW_UNLESS(!device_joints_.empty(), "JointStateRetargeter(): node '", this->name(), "': device_joints is empty");
  RequireUnique(device_joints_, this->name(), "device_joints");
  AddInput(std::string(kJointsInput), GroupType::NamedScalars("joints", device_joints_), /*optional=*/true);
  if (mode_ == JointStateRetargeterMode::kJoint) {
    ConfigureJointMode(config);
  } else {
    ConfigureEePoseMode(config);
  }
}

void JointStateRetargeter::ConfigureJointMode(JointStateRetargeterConfig& config) {
  const std::string& node = this->name();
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
    const bool constant = !Contains(device_joints_, device) && config.offset.count(target) > 0;
    TB_THROW_UNLESS(constant || Contains(device_joints_, device), "JointStateRetargeter(): node '", node,
                    "': target joint '", target, "' has no device joint: no joint_map entry maps to it and there is "
                    "no device joint of that name; the device joints are ", FormatNameList(device_joints_),
                    " (give it an offset to make it a constant target)");
    mappings_.push_back(TargetMapping{constant ? kConstantTarget : IndexIn(device_joints_, device),
                                      ValueOr(config.scale, target, 1.0),
                                      ValueOr(config.offset, target, 0.0), ValueOr(config.sign, target, 1.0)});
  }
  last_targets_.assign(targets_.size(), 0.0);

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

void JointStateRetargeter::ConfigureEePoseMode(const JointStateRetargeterConfig& config) {
  const std::string& node = this->name();
  TB_THROW_UNLESS(config.urdf_path.has_value() && config.ee_link.has_value(), "JointStateRetargeter(): node '", node,
                  "': ee_pose mode requires urdf_path and ee_link");
  TB_THROW_UNLESS(config.target_joints.empty() && config.joint_map.empty() && config.scale.empty() &&
                      config.offset.empty() && config.sign.empty(),
                  "JointStateRetargeter(): node '", node,
                  "': target_joints, joint_map, scale, offset and sign apply to joint mode only");
  model_.emplace(kin::Model::FromUrdfFile(*config.urdf_path));
  data_.emplace(*model_);
  TB_THROW_UNLESS(model_->HasLink(*config.ee_link), "JointStateRetargeter(): node '", node, "': ee_link '",
                  *config.ee_link, "' not found in URDF '", *config.urdf_path, "'; its links are ",
                  FormatNameList(model_->link_names()));
  ee_link_ = model_->FindLink(*config.ee_link);
  TB_THROW_UNLESS(!model_->ChainJoints(ee_link_).empty(), "JointStateRetargeter(): node '", node, "': ee_link '",
                  *config.ee_link, "' has no movable joint between it and the URDF root '",
                  model_->link_name(kin::LinkIndex{0}), "', so its pose would never change; name the end effector");

  // A chain joint the device does not drive would sit at zero for ever: refuse it.
  std::vector<std::string> missing;
  for (kin::JointIndex joint : model_->ChainJoints(ee_link_)) {
    if (!Contains(device_joints_, model_->joint(joint).name)) missing.push_back(model_->joint(joint).name);
  }
  TB_THROW_UNLESS(missing.empty(), "JointStateRetargeter(): node '", node, "': URDF joints ", FormatNameList(missing),
                  " on the chain to '", *config.ee_link, "' are not device joints; device_joints is ",
                  FormatNameList(device_joints_));
  for (std::size_t d = 0; d < device_joints_.size(); ++d) {
    if (model_->HasJoint(device_joints_[d])) {
      fk_feeds_.push_back(FkFeed{d, model_->FindJoint(device_joints_[d]).value});
    }
  }
  q_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(model_->num_joints()));
  if (Contains(device_joints_, config.gripper_joint)) gripper_index_ = IndexIn(device_joints_, config.gripper_joint);

  if (config.clutch) {
    AddInput(std::string(kRobotEePoseInput), TransformMatrix(), /*optional=*/true);
    has_robot_ee_input_ = true;
  }
  AddOutput(std::string(kEePoseOutput), GroupType("ee_pose", {SlotType::Array("pose", DType::kFloat32, {7})}),
            /*optional=*/false);
  AddOutput(std::string(kGripperCommandOutput),
            GroupType("gripper_command", {SlotType::Float(std::string(kGripperValueSlot))}), /*optional=*/false);

  const bool normalize = config.gripper_open.has_value() && config.gripper_close.has_value();
  ParameterState& parameters = this->parameters();
  parameters.Add(ParameterSpec::Float("gripper_open", "gripper joint value that means open (closedness 0)",
                                      config.gripper_open.value_or(0.0)),
                 [this](const ParameterValue& v) { gripper_open_ = std::get<double>(v); });
  parameters.Add(ParameterSpec::Float("gripper_close", "gripper joint value that means closed (closedness 1)",
                                      config.gripper_close.value_or(0.0)),
                 [this](const ParameterValue& v) { gripper_close_ = std::get<double>(v); });
  parameters.Add(ParameterSpec::Bool("gripper_normalize",
                                     "emit closedness in [0, 1] between gripper_open and gripper_close (else raw)",
                                     normalize),
                 [this](const ParameterValue& v) { gripper_normalize_ = std::get<bool>(v); });
  parameters.Add(ParameterSpec::Bool("clutch", "rebase the position on the first RUNNING frame", config.clutch),
                 [this](const ParameterValue& v) { clutch_ = std::get<bool>(v); });
}

std::optional<DeviceJointAffine> JointStateRetargeter::DeviceJointAffineOf(std::string_view label) const {
  if (mode_ != JointStateRetargeterMode::kJoint) return std::nullopt;
  for (std::size_t t = 0; t < targets_.size(); ++t) {
    if (targets_[t] != label) continue;
    const TargetMapping& m = mappings_[t];
    if (m.device_index == kConstantTarget) return std::nullopt;  // follows no device joint
    return DeviceJointAffine{device_joints_[m.device_index], m.sign * m.scale, m.offset};
  }
  return std::nullopt;
}

void JointStateRetargeter::Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) {
  if (mode_ == JointStateRetargeterMode::kJoint) {
    ComputeJoints(inputs, outputs, context);
  } else {
    ComputeEePose(inputs, outputs, context);
  }
}

void JointStateRetargeter::ComputeJoints(const NodeInputs& inputs, NodeOutputs& outputs,
                                         const ComputeContext& context) {
  if (context.reset) std::fill(last_targets_.begin(), last_targets_.end(), 0.0);
  const GroupBuffer& joints = inputs[0];
  if (joints.present()) {
    for (std::size_t t = 0; t < mappings_.size(); ++t) {
      const TargetMapping& m = mappings_[t];
      const double device = m.device_index == kConstantTarget ? 0.0 : joints.float_at(m.device_index);
      last_targets_[t] = m.offset + m.sign * m.scale * device;
    }
  }
  GroupBuffer& targets = outputs[0];
  for (std::size_t t = 0; t < last_targets_.size(); ++t) targets.set_float(t, last_targets_[t]);
}

void JointStateRetargeter::ComputeEePose(const NodeInputs& inputs, NodeOutputs& outputs,
                                         const ComputeContext& context) {
  constexpr std::array<double, 7> kIdentityPose{0, 0, 0, 0, 0, 0, 1};
  const bool running = context.execution_state == ExecutionState::kRunning;
  if (context.reset) {
    latched_ = false;
    last_pose_ = kIdentityPose;
    last_gripper_ = 0.0;
  }
  if (clutch_ && !running) latched_ = false;  // re-arm, but keep the last engaged pose (see the header)

  const GroupBuffer& joints = inputs[0];
  if (!joints.present()) {
    EmitEePose(outputs);
    return;
  }

  const double raw = gripper_index_ ? joints.float_at(*gripper_index_) : 0.0;
  if (gripper_normalize_ && gripper_close_ != gripper_open_) {
    last_gripper_ = std::clamp((raw - gripper_open_) / (gripper_close_ - gripper_open_), 0.0, 1.0);
  } else {
    last_gripper_ = raw;
  }

  for (const FkFeed& feed : fk_feeds_) q_[static_cast<Eigen::Index>(feed.q_index)] = joints.float_at(feed.device_index);
  kin::ForwardKinematics(*model_, *data_, q_);
  const kin::Pose X_WE = kin::LinkPose(*model_, *data_, ee_link_);
  Eigen::Vector3d p_WE(X_WE[0], X_WE[1], X_WE[2]);

  if (clutch_) {
    if (!latched_) {
      if (!running) {
        EmitEePose(outputs);  // held pose, live gripper
        return;
      }
      latched_ = true;
      p_origin_ = p_WE;
      p_home_ = p_WE;
      if (has_robot_ee_input_ && inputs[1].present()) {
        std::span<const float> world_T_ee = inputs[1].array<float>(0);  // row-major 4x4: translation in column 3
        p_home_ = Eigen::Vector3d(world_T_ee[3], world_T_ee[7], world_T_ee[11]);
      }
    }
    p_WE = p_home_ + (p_WE - p_origin_);
  }
  for (int i = 0; i < 3; ++i) last_pose_[static_cast<std::size_t>(i)] = p_WE[i];
  for (int i = 3; i < 7; ++i) last_pose_[static_cast<std::size_t>(i)] = X_WE[i];
  EmitEePose(outputs);
}

void JointStateRetargeter::EmitEePose(NodeOutputs& outputs) const {
  std::span<float> pose = outputs[0].mutable_array<float>(0);
  for (std::size_t i = 0; i < pose.size(); ++i) pose[i] = static_cast<float>(last_pose_[i]);
  outputs[1].set_float(0, last_gripper_);
}

}  // namespace tb::retarget
