#pragma once

// Root (locomotion) commands [vel_x, vel_y, rot_vel_z, hip_height] for a legged robot: a fixed standing command,
// one from the two controllers' thumbsticks, and one from a 3-axis foot pedal (upstream's
// LocomotionFixedRootCmdRetargeter and LocomotionRootCmdRetargeter,
// NVIDIA/IsaacTeleop@eb2cbd57:src/python/isaacteleop/retargeters/locomotion_retargeter.py, and
// FootPedalRootCmdRetargeter, NVIDIA/IsaacTeleop@eb2cbd57:src/python/isaacteleop/retargeters/foot_pedal_retargeter.py).
//
// Every output is "root_command": group "root_command" with one float32 array "command" of shape (4,), as upstream.
//
// LocomotionFixedRootCmdRetargeter: no inputs; emits [0, 0, 0, hip_height].
//
// LocomotionRootCmdRetargeter: inputs "controller_left", "controller_right" (ControllerInput, optional; an absent
// controller reads 0 on both sticks). State: the hip height, initial_hip_height at start and after a reset. Every
// frame, with or without controllers:
//   hip = clamp(hip + right_y · dt · rotation_scale, 0.4, 1.0)
//   command = [left_y · movement_scale, −left_x · movement_scale, −right_x, hip]
// rotation_scale scales the hip-height rate and the yaw rate −right_x is unscaled: upstream's actual behaviour.
//
// FootPedalRootCmdRetargeter: input "pedals" (Generic3AxisPedalInput, optional). Stateless. Absent pedals give
// [0, 0, 0, max_squat_pos]. Otherwise, with L and R the left and right pedals after a symmetric deadzone
// (|v| <= deadzone_threshold reads 0; the rudder has none) and p = max(L, R):
//   vertical mode: if L > 0, hip = clamp(max_squat − L (max_squat − min_squat), min_squat, max_squat);
//   horizontal mode: vel_x = clip((R − L) · max_linear_vel_mps, ±max_linear_vel_mps);
//   both modes: if p > strafe_pedal_pressed_threshold and |rudder| > strafe_rudder_threshold, strafe:
//     vel_x = 0, vel_y = clip(rudder · max_linear_vel_mps · p, ±max_linear_vel_mps);
//   if p <= strafe_pedal_pressed_threshold and |rudder| > yaw_rudder_threshold, yaw = clip(rudder ·
//     max_angular_vel_radps, ±max_angular_vel_radps) (a pressed pedal, even the unused right one in vertical mode,
//     suppresses yaw). Vertical mode still strafes, as upstream.
//
// Not upstream: numeric settings must be finite; the pedal mode is an enum (upstream's string treats anything
// but "vertical" as horizontal). A NaN stick or pedal reading is read as 0 (centred / released), where upstream
// would emit NaN velocities (or, for a NaN right_y, jump the hip to 1.0). No live parameters (upstream has none).
// Allocation-free per frame.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "retarget/graph/node.h"
#include "retarget/graph/tensor_types.h"

namespace tb::retarget {

/// "root_command": one float32 array "command" (4,) = [vel_x, vel_y, rot_vel_z, hip_height].
GroupType RootCommandGroup();

/// Upstream's LocomotionFixedRootCmdRetargeterConfig.
struct LocomotionFixedRootCmdRetargeterConfig {
  double hip_height = 0.72;  ///< m
};

class LocomotionFixedRootCmdRetargeter final : public Node {
 public:
  static constexpr std::string_view kKind = "LocomotionFixedRootCmdRetargeter";
  static constexpr std::string_view kRootCommandOutput = "root_command";
  static constexpr std::string_view kCommandSlot = "command";

  /// @throws std::exception naming the node if hip_height is not finite.
  explicit LocomotionFixedRootCmdRetargeter(std::string name, LocomotionFixedRootCmdRetargeterConfig config = {});

  std::string_view kind() const override { return kKind; }
  const LocomotionFixedRootCmdRetargeterConfig& config() const { return config_; }

  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) override;

 private:
  LocomotionFixedRootCmdRetargeterConfig config_;
};

/// Upstream's LocomotionRootCmdRetargeterConfig: every field and default.
struct LocomotionRootCmdRetargeterConfig {
  double initial_hip_height = 0.72;  ///< m; also the height after a reset
  double movement_scale = 0.5;       ///< left stick to linear velocity
  double rotation_scale = 0.35;      ///< right stick y to hip-height rate (m/s); despite the name, not the yaw
  double dt = 1.0 / 60.0;            ///< the assumed frame period (s) of the hip-height integration
};

class LocomotionRootCmdRetargeter final : public Node {
 public:
  static constexpr std::string_view kKind = "LocomotionRootCmdRetargeter";
  static constexpr std::string_view kControllerLeftInput = "controller_left";
  static constexpr std::string_view kControllerRightInput = "controller_right";
  static constexpr std::string_view kRootCommandOutput = "root_command";
  static constexpr std::string_view kCommandSlot = "command";
  static constexpr double kMinHipHeight = 0.4;  ///< m
  static constexpr double kMaxHipHeight = 1.0;  ///< m

  /// @throws std::exception naming the node if a setting is not finite.
  explicit LocomotionRootCmdRetargeter(std::string name, LocomotionRootCmdRetargeterConfig config = {});

  std::string_view kind() const override { return kKind; }
  const LocomotionRootCmdRetargeterConfig& config() const { return config_; }
  /// The integrated hip height (m), double precision (the output is its float32 rounding).
  double hip_height() const { return hip_height_; }

  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) override;

 private:
  LocomotionRootCmdRetargeterConfig config_;
  double hip_height_;
};

enum class FootPedalMode : std::uint8_t { kHorizontal, kVertical };

/// "horizontal" or "vertical".
std::string_view FootPedalModeName(FootPedalMode mode);
/// The mode called `name` ("horizontal" or "vertical"), or std::nullopt.
std::optional<FootPedalMode> ParseFootPedalMode(std::string_view name);

/// Upstream's FootPedalRootCmdRetargeterConfig: every field and default.
struct FootPedalRootCmdRetargeterConfig {
  double max_linear_vel_mps = 1.0;
  double max_angular_vel_radps = 1.0;
  double min_squat_pos = 0.4;   ///< m: the hip height with the left pedal fully down (vertical mode)
  double max_squat_pos = 0.72;  ///< m: the standing hip height
  double deadzone_threshold = 0.05;
  double yaw_rudder_threshold = 0.1;
  double strafe_rudder_threshold = 0.2;
  double strafe_pedal_pressed_threshold = 0.1;
  FootPedalMode mode = FootPedalMode::kHorizontal;
};

class FootPedalRootCmdRetargeter final : public Node {
 public:
  static constexpr std::string_view kKind = "FootPedalRootCmdRetargeter";
  static constexpr std::string_view kPedalsInput = "pedals";
  static constexpr std::string_view kRootCommandOutput = "root_command";
  static constexpr std::string_view kCommandSlot = "command";

  /// @throws std::exception naming the node if a setting is not finite.
  explicit FootPedalRootCmdRetargeter(std::string name, FootPedalRootCmdRetargeterConfig config = {});

  std::string_view kind() const override { return kKind; }
  const FootPedalRootCmdRetargeterConfig& config() const { return config_; }

  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) override;

 private:
  FootPedalRootCmdRetargeterConfig config_;
};

}  // namespace tb::retarget
