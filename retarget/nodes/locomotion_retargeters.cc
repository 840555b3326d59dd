#include "retarget/nodes/locomotion_retargeters.h"

#include <algorithm>
#include <cmath>
#include <span>
#include <utility>

#include "retarget/core/error.h"
#include "retarget/graph/standard_groups.h"

namespace tb::retarget {
namespace {

// Checks that a numeric setting is finite; `prefix` names the node.
void RequireFinite(const std::string& prefix, std::string_view field, double value) {
  TB_THROW_UNLESS(std::isfinite(value), prefix, field, " must be finite, got ", value);
}

// A NaN analog reading (stick, pedal) is read as centred / released.
double ReadAnalog(const GroupBuffer& group, std::size_t slot) {
  const double value = group.float_at(slot);
  return std::isnan(value) ? 0.0 : value;
}

void WriteCommand(GroupBuffer& output, double vel_x, double vel_y, double rot_vel_z, double hip_height) {
  const std::span<float> command = output.mutable_array<float>(0);
  command[0] = static_cast<float>(vel_x);
  command[1] = static_cast<float>(vel_y);
  command[2] = static_cast<float>(rot_vel_z);
  command[3] = static_cast<float>(hip_height);
}

}  // namespace

GroupType RootCommandGroup() {
  return GroupType("root_command", {SlotType::Array("command", DType::kFloat32, {4})});
}

// ---- LocomotionFixedRootCmdRetargeter ----

LocomotionFixedRootCmdRetargeter::LocomotionFixedRootCmdRetargeter(std::string name,
                                                                   LocomotionFixedRootCmdRetargeterConfig config)
    : Node(std::move(name)), config_(config) {
  RequireFinite("LocomotionFixedRootCmdRetargeter(): node '" + this->name() + "': ", "hip_height",
                config_.hip_height);
  AddOutput(std::string(kRootCommandOutput), RootCommandGroup(), /*optional=*/false);
}

void LocomotionFixedRootCmdRetargeter::Compute(const NodeInputs& /*inputs*/, NodeOutputs& outputs,
                                               const ComputeContext& /*context*/) {
  WriteCommand(outputs[0], 0.0, 0.0, 0.0, config_.hip_height);
}

// ---- LocomotionRootCmdRetargeter ----

LocomotionRootCmdRetargeter::LocomotionRootCmdRetargeter(std::string name, LocomotionRootCmdRetargeterConfig config)
    : Node(std::move(name)), config_(config), hip_height_(config.initial_hip_height) {
  const std::string prefix = "LocomotionRootCmdRetargeter(): node '" + this->name() + "': ";
  RequireFinite(prefix, "initial_hip_height", config_.initial_hip_height);
  RequireFinite(prefix, "movement_scale", config_.movement_scale);
  RequireFinite(prefix, "rotation_scale", config_.rotation_scale);
  RequireFinite(prefix, "dt", config_.dt);
  AddInput(std::string(kControllerLeftInput), ControllerInput(), /*optional=*/true);
  AddInput(std::string(kControllerRightInput), ControllerInput(), /*optional=*/true);
  AddOutput(std::string(kRootCommandOutput), RootCommandGroup(), /*optional=*/false);
}

void LocomotionRootCmdRetargeter::Compute(const NodeInputs& inputs, NodeOutputs& outputs,
                                          const ComputeContext& context) {
  if (context.reset) hip_height_ = config_.initial_hip_height;
  double left_x = 0.0;
  double left_y = 0.0;
  double right_x = 0.0;
  double right_y = 0.0;
  if (const GroupBuffer& left = inputs[0]; left.present()) {
    left_x = ReadAnalog(left, kControllerThumbstickX);
    left_y = ReadAnalog(left, kControllerThumbstickY);
  }
  if (const GroupBuffer& right = inputs[1]; right.present()) {
    right_x = ReadAnalog(right, kControllerThumbstickX);
    right_y = ReadAnalog(right, kControllerThumbstickY);
  }
  // Upstream integrates the hip height with rotation_scale, every frame, controllers or not.
  hip_height_ += right_y * config_.dt * config_.rotation_scale;
  hip_height_ = std::max(kMinHipHeight, std::min(kMaxHipHeight, hip_height_));
  WriteCommand(outputs[0], left_y * config_.movement_scale, -(left_x * config_.movement_scale), -right_x,
               hip_height_);
}

// ---- FootPedalRootCmdRetargeter ----

std::string_view FootPedalModeName(FootPedalMode mode) {
  return mode == FootPedalMode::kVertical ? "vertical" : "horizontal";
}

std::optional<FootPedalMode> ParseFootPedalMode(std::string_view name) {
  if (name == "horizontal") return FootPedalMode::kHorizontal;
  if (name == "vertical") return FootPedalMode::kVertical;
  return std::nullopt;
}

FootPedalRootCmdRetargeter::FootPedalRootCmdRetargeter(std::string name, FootPedalRootCmdRetargeterConfig config)
    : Node(std::move(name)), config_(config) {
  const std::string prefix = "FootPedalRootCmdRetargeter(): node '" + this->name() + "': ";
  RequireFinite(prefix, "max_linear_vel_mps", config_.max_linear_vel_mps);
  RequireFinite(prefix, "max_angular_vel_radps", config_.max_angular_vel_radps);
  RequireFinite(prefix, "min_squat_pos", config_.min_squat_pos);
  RequireFinite(prefix, "max_squat_pos", config_.max_squat_pos);
  RequireFinite(prefix, "deadzone_threshold", config_.deadzone_threshold);
  RequireFinite(prefix, "yaw_rudder_threshold", config_.yaw_rudder_threshold);
  RequireFinite(prefix, "strafe_rudder_threshold", config_.strafe_rudder_threshold);
  RequireFinite(prefix, "strafe_pedal_pressed_threshold", config_.strafe_pedal_pressed_threshold);
  AddInput(std::string(kPedalsInput), Generic3AxisPedalInput(), /*optional=*/true);
  AddOutput(std::string(kRootCommandOutput), RootCommandGroup(), /*optional=*/false);
}

void FootPedalRootCmdRetargeter::Compute(const NodeInputs& inputs, NodeOutputs& outputs,
                                         const ComputeContext& /*context*/) {
  const FootPedalRootCmdRetargeterConfig& c = config_;
  double vel_x = 0.0;
  double vel_y = 0.0;
  double rot_vel_z = 0.0;
  double hip_height = c.max_squat_pos;
  const GroupBuffer& pedals = inputs[0];
  if (!pedals.present()) {
    WriteCommand(outputs[0], vel_x, vel_y, rot_vel_z, hip_height);
    return;
  }
  const auto deadzone = [&c](double value) { return std::abs(value) <= c.deadzone_threshold ? 0.0 : value; };
  const double left = deadzone(ReadAnalog(pedals, kPedalLeftPedal));
  const double right = deadzone(ReadAnalog(pedals, kPedalRightPedal));
  const double rudder = ReadAnalog(pedals, kPedalRudder);  // no deadzone, as upstream
  const double max_pedal = std::max(left, right);
  const double max_lin = c.max_linear_vel_mps;
  const double max_ang = c.max_angular_vel_radps;
  // np.clip(x, lo, hi) is min(max(x, lo), hi).
  const auto clip = [](double value, double limit) { return std::min(std::max(value, -limit), limit); };

  if (c.mode == FootPedalMode::kVertical) {
    if (left > 0) {
      hip_height = c.max_squat_pos - left * (c.max_squat_pos - c.min_squat_pos);
      hip_height = std::max(c.min_squat_pos, std::min(c.max_squat_pos, hip_height));
    }
  } else {
    vel_x = clip((right - left) * max_lin, max_lin);
  }
  if (max_pedal > c.strafe_pedal_pressed_threshold) {
    if (std::abs(rudder) > c.strafe_rudder_threshold) {
      vel_x = 0.0;
      vel_y = clip(rudder * max_lin * max_pedal, max_lin);
    }
  } else if (std::abs(rudder) > c.yaw_rudder_threshold) {
    rot_vel_z = clip(rudder * max_ang, max_ang);
  }
  WriteCommand(outputs[0], vel_x, vel_y, rot_vel_z, hip_height);
}

}  // namespace tb::retarget
