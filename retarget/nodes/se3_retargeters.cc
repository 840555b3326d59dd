#include "retarget/nodes/se3_retargeters.h"

#include <cmath>
#include <numbers>

#include "retarget/core/error.h"
#include "retarget/graph/parameter_state.h"
#include "retarget/graph/standard_groups.h"
#include "retarget/nodes/rotations.h"

namespace tb::retarget {
namespace {

constexpr double kMaxOffsetDeg = 180.0;   // rotation_offset_rpy bounds, each element
constexpr double kMaxOffsetM = 2.0;       // position_offset_xyz bounds, each element

GroupType InputGroup(Se3InputKind kind) {
  return kind == Se3InputKind::kHand ? HandInput() : ControllerInput();
}

const std::vector<std::string> kDeltaLabels = {"dx", "dy", "dz", "rot_x", "rot_y", "rot_z"};

// Joint `joint`'s position and rotation from a HandInput group; rotation nullopt when its quaternion is unusable.
void ReadHandJoint(const GroupBuffer& hand, HandJoint joint, Eigen::Vector3d& position,
                   std::optional<Eigen::Quaterniond>& rotation) {
  const auto j = static_cast<std::size_t>(joint);
  const std::span<const float> positions = hand.array<float>(kHandJointPositions);
  const std::span<const float> orientations = hand.array<float>(kHandJointOrientations);
  position = ReadVector3(positions.subspan(3 * j, 3));
  rotation = ReadQuaternion(orientations.subspan(4 * j, 4));
  if (!position.allFinite()) rotation.reset();
}

bool JointValid(const GroupBuffer& hand, HandJoint joint) {
  return hand.array<std::uint8_t>(kHandJointValid)[static_cast<std::size_t>(joint)] != 0;
}

}  // namespace

Se3InputKind ParseSe3InputDevice(std::string_view input_device) {
  // Upstream tests substrings, so any name containing "hand" or "controller" is accepted (hand first).
  if (input_device.find("hand") != std::string_view::npos) return Se3InputKind::kHand;
  if (input_device.find("controller") != std::string_view::npos) return Se3InputKind::kController;
  TB_THROW("Unknown input device: ", input_device,
           " (expected hand_left, hand_right, controller_left or controller_right)");
}

Se3Reading ReadSe3Input(const GroupBuffer& input, Se3InputKind kind, bool use_joint_valid) {
  Se3Reading reading;
  if (kind == Se3InputKind::kController) {
    if (!input.bool_at(kControllerGripIsValid)) return reading;
    const Eigen::Vector3d position = ReadVector3(input.array<float>(kControllerGripPosition));
    const std::optional<Eigen::Quaterniond> rotation = ReadQuaternion(input.array<float>(kControllerGripOrientation));
    if (!rotation || !position.allFinite()) return reading;
    reading.usable = true;
    reading.wrist_position = position;
    reading.wrist_rotation = *rotation;
    return reading;
  }
  std::optional<Eigen::Quaterniond> rotation;
  if (!use_joint_valid || JointValid(input, HandJoint::kWrist)) {
    ReadHandJoint(input, HandJoint::kWrist, reading.wrist_position, rotation);
    if (!rotation) return reading;
    reading.wrist_rotation = *rotation;
  }
  reading.usable = true;
  std::optional<Eigen::Quaterniond> thumb;
  std::optional<Eigen::Quaterniond> index;
  if (!use_joint_valid || JointValid(input, HandJoint::kThumbTip)) {
    ReadHandJoint(input, HandJoint::kThumbTip, reading.thumb_position, thumb);
  }
  if (!use_joint_valid || JointValid(input, HandJoint::kIndexTip)) {
    ReadHandJoint(input, HandJoint::kIndexTip, reading.index_position, index);
  }
  if (thumb && index) {
    reading.has_tips = true;
    reading.thumb_rotation = *thumb;
    reading.index_rotation = *index;
  }
  return reading;
}

// ---- Se3AbsRetargeter ----

Se3AbsRetargeter::Se3AbsRetargeter(Se3RetargeterConfig config, std::string name)
    : Node(std::move(name)), config_(std::move(config)), input_kind_(ParseSe3InputDevice(config_.input_device)) {
  AddInput(config_.input_device, InputGroup(input_kind_), /*optional=*/true);
  AddOutput(std::string(kEePoseOutput),
            GroupType("ee_pose", {SlotType::Array("pose", DType::kFloat32, {7})}), /*optional=*/false);

  // The parameters' sync functions write config_ (and the offset quaternion) at the next frame boundary; Add calls
  // each once now, which also validates the configured offsets against the bounds.
  ParameterState& parameters = this->parameters();
  ParameterSpec rpy = ParameterSpec::Vector(
      "rotation_offset_rpy", "rotation offset, intrinsic XYZ Euler angles (deg)", {"roll", "pitch", "yaw"},
      {config_.target_offset_roll, config_.target_offset_pitch, config_.target_offset_yaw}, -kMaxOffsetDeg,
      kMaxOffsetDeg);
  parameters.Add(std::move(rpy), [this](const ParameterValue& value) {
    const auto& v = std::get<std::vector<double>>(value);
    SetRotationOffset(v[0], v[1], v[2]);
  });
  parameters.Add(ParameterSpec::Vector("position_offset_xyz", "position offset in the base frame (m)", {"x", "y", "z"},
                                       {config_.target_offset_x, config_.target_offset_y, config_.target_offset_z},
                                       -kMaxOffsetM, kMaxOffsetM),
                 [this](const ParameterValue& value) {
                   const auto& v = std::get<std::vector<double>>(value);
                   config_.target_offset_x = v[0];
                   config_.target_offset_y = v[1];
                   config_.target_offset_z = v[2];
                 });
  parameters.Add(ParameterSpec::Bool("zero_out_xy_rotation", "keep only the heading and point down",
                                     config_.zero_out_xy_rotation),
                 [this](const ParameterValue& value) { config_.zero_out_xy_rotation = std::get<bool>(value); });
  parameters.Add(ParameterSpec::Bool("use_wrist_rotation", "the wrist's rotation rather than the fingertips'",
                                     config_.use_wrist_rotation),
                 [this](const ParameterValue& value) { config_.use_wrist_rotation = std::get<bool>(value); });
  parameters.Add(ParameterSpec::Bool("use_wrist_position", "the wrist's position rather than the fingertips' midpoint",
                                     config_.use_wrist_position),
                 [this](const ParameterValue& value) { config_.use_wrist_position = std::get<bool>(value); });
}

void Se3AbsRetargeter::SetRotationOffset(double roll_deg, double pitch_deg, double yaw_deg) {
  config_.target_offset_roll = roll_deg;
  config_.target_offset_pitch = pitch_deg;
  config_.target_offset_yaw = yaw_deg;
  offset_rotation_ = QuaternionFromIntrinsicXyzDegrees(roll_deg, pitch_deg, yaw_deg);
}

std::vector<std::string> Se3AbsRetargeter::OutputElementLabels(std::size_t /*output*/) const { return kPoseLabels; }

void Se3AbsRetargeter::Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) {
  std::span<float> out = outputs[0].mutable_array<float>(0);
  if (context.reset) last_pose_ = {0, 0, 0, 0, 0, 0, 1};
  const GroupBuffer& input = inputs[0];
  const Se3Reading reading = input.present() ? ReadSe3Input(input, input_kind_, /*use_joint_valid=*/true)
                                             : Se3Reading{};
  if (reading.usable) {
    Eigen::Vector3d position = reading.wrist_position;
    Eigen::Quaterniond base = reading.wrist_rotation;
    if (!config_.use_wrist_position && reading.has_tips) {
      position = 0.5 * (reading.thumb_position + reading.index_position);
    }
    if (!config_.use_wrist_rotation && reading.has_tips) {
      base = Slerp(reading.thumb_rotation, reading.index_rotation, 0.5);
    }
    Eigen::Quaterniond final_rotation = base * offset_rotation_;
    position += base * Eigen::Vector3d(config_.target_offset_x, config_.target_offset_y, config_.target_offset_z);
    if (config_.zero_out_xy_rotation) {
      final_rotation = ElementaryZ(IntrinsicZyxYaw(final_rotation)) * ElementaryX(std::numbers::pi);
    }
    WritePose(position, final_rotation, last_pose_);
  }
  for (std::size_t i = 0; i < last_pose_.size(); ++i) out[i] = last_pose_[i];
}

// ---- Se3RelRetargeter ----

Se3RelRetargeter::Se3RelRetargeter(Se3RetargeterConfig config, std::string name)
    : Node(std::move(name)), config_(std::move(config)), input_kind_(ParseSe3InputDevice(config_.input_device)) {
  const std::string prefix = "Se3RelRetargeter(): node '" + this->name() + "': ";
  TB_THROW_UNLESS(std::isfinite(config_.delta_pos_scale_factor), prefix,
                  "delta_pos_scale_factor must be finite, got ", config_.delta_pos_scale_factor);
  TB_THROW_UNLESS(std::isfinite(config_.delta_rot_scale_factor), prefix,
                  "delta_rot_scale_factor must be finite, got ", config_.delta_rot_scale_factor);
  TB_THROW_UNLESS(config_.alpha_pos > 0 && config_.alpha_pos <= 1, prefix, "alpha_pos must be in (0, 1], got ",
                  config_.alpha_pos);
  TB_THROW_UNLESS(config_.alpha_rot > 0 && config_.alpha_rot <= 1, prefix, "alpha_rot must be in (0, 1], got ",
                  config_.alpha_rot);
  AddInput(config_.input_device, InputGroup(input_kind_), /*optional=*/true);
  AddOutput(std::string(kEeDeltaOutput),
            GroupType("ee_delta", {SlotType::Array("delta", DType::kFloat32, {6})}), /*optional=*/false);
}

std::vector<std::string> Se3RelRetargeter::OutputElementLabels(std::size_t /*output*/) const { return kDeltaLabels; }

void Se3RelRetargeter::ClearState() {
  first_frame_ = true;
  smoothed_position_.setZero();
  smoothed_rotation_.setZero();
  previous_ = Se3Reading{};
}

void Se3RelRetargeter::Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) {
  std::span<float> out = outputs[0].mutable_array<float>(0);
  for (float& v : out) v = 0.0f;
  if (context.reset) ClearState();
  const GroupBuffer& input = inputs[0];
  if (!input.present()) return;  // zeros; the baseline stays, so the next delta spans the gap (as upstream)
  const Se3Reading now = ReadSe3Input(input, input_kind_, /*use_joint_valid=*/false);
  if (!now.usable) {  // a lost grip: zero the smoothers and take a new baseline on the next valid frame
    ClearState();
    return;
  }
  if (first_frame_) {
    previous_ = now;
    first_frame_ = false;
    return;
  }
  const bool tips = now.has_tips && previous_.has_tips;
  Eigen::Vector3d delta_position = now.wrist_position - previous_.wrist_position;
  Eigen::Vector3d delta_rotation = RotationVector(now.wrist_rotation * previous_.wrist_rotation.conjugate());
  if (!config_.use_wrist_position && tips) {
    delta_position = 0.5 * ((now.thumb_position - previous_.thumb_position) +
                            (now.index_position - previous_.index_position));
  }
  if (!config_.use_wrist_rotation && tips) {
    delta_rotation = 0.5 * (RotationVector(now.thumb_rotation * previous_.thumb_rotation.conjugate()) +
                            RotationVector(now.index_rotation * previous_.index_rotation.conjugate()));
  }
  if (config_.zero_out_xy_rotation) delta_rotation.head<2>().setZero();

  smoothed_position_ = config_.alpha_pos * delta_position + (1.0 - config_.alpha_pos) * smoothed_position_;
  smoothed_rotation_ = config_.alpha_rot * delta_rotation + (1.0 - config_.alpha_rot) * smoothed_rotation_;
  if (smoothed_position_.norm() < kPositionThreshold) smoothed_position_.setZero();
  if (smoothed_rotation_.norm() < kRotationThreshold) smoothed_rotation_.setZero();
  const Eigen::Vector3d position_out = smoothed_position_ * config_.delta_pos_scale_factor;
  const Eigen::Vector3d rotation_out = smoothed_rotation_ * config_.delta_rot_scale_factor;
  for (int i = 0; i < 3; ++i) {
    out[static_cast<std::size_t>(i)] = static_cast<float>(position_out[i]);
    out[static_cast<std::size_t>(i + 3)] = static_cast<float>(rotation_out[i]);
  }
  previous_ = now;
}

}  // namespace tb::retarget
