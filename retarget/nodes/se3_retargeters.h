#pragma once

// Se3AbsRetargeter and Se3RelRetargeter: a hand or a motion controller to an end-effector pose or pose delta, after
// Isaac Teleop's (NVIDIA/IsaacTeleop@eb2cbd57:src/python/isaacteleop/retargeters/se3_retargeter.py; the interface in
// docs/source/references/retargeting/). Config fields, defaults, input and output names are upstream's.
//
// Input  `<input_device>` (optional): HandInput for "hand_left"/"hand_right", ControllerInput for
//        "controller_left"/"controller_right".
// Output Abs: "ee_pose", float32 [x, y, z, qx, qy, qz, qw]. Rel: "ee_delta", float32 [dx, dy, dz, rvx, rvy, rvz].
//
// Se3AbsRetargeter, per frame: a reset returns the held pose to the origin; an absent input, an invalid grip, or a
// grip whose position or quaternion is not usable holds the last pose. The wrist (the controller's grip pose, or the
// hand's WRIST joint when valid) gives the position -- or the midpoint of the thumb and index tips when both are
// valid and use_wrist_position is off -- and the rotation -- or the halfway slerp of the two tips' rotations when
// use_wrist_rotation is off. Then final = base * offset_rotation, position += base.rotate(offset_position) (the
// base's rotation, not the final one), and, with zero_out_xy_rotation, final = Rz(heading of final) * Rx(180 deg):
// the pose keeps only its heading and points down. All in double; emitted as float32.
//
// Se3RelRetargeter, per frame: deltas of the wrist (or the tips' mean) since the last frame -- position
// difference, rotation vector of R_now * R_prev^-1 (a world-frame delta) -- smoothed by an exponential moving
// average (s = alpha * x + (1 - alpha) * s; |s| below 1 mm or 0.01 rad is zeroed), times the scale factors. The first
// frame (and the first after a reset or a lost grip) only takes the baseline and emits zeros. An absent input emits
// zeros and keeps the baseline, so the next delta spans the gap (upstream's behaviour). An invalid grip emits zeros,
// clears the smoothers and re-takes the baseline on the next valid frame.
//
// Deviations from upstream, on purpose:
//   - a present grip or hand joint whose quaternion is zero or not finite (or whose position is not finite) is not
//     used: Abs holds its pose, Rel emits zeros and re-baselines. Upstream raises inside scipy (a zero quaternion) or
//     propagates NaN into every later frame.
// As upstream, Abs reads a hand's joints only where their valid flags are set (an all-invalid hand gives the origin
// pose), while Rel reads the wrist and tips whatever their flags.

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Geometry>

#include "retarget/graph/node.h"

namespace tb::retarget {

/// Upstream's Se3RetargeterConfig, shared by both retargeters (the Abs-only and Rel-only fields are marked).
struct Se3RetargeterConfig {
  /// "hand_left", "hand_right", "controller_left" or "controller_right": the input's name and kind.
  std::string input_device = "hand_right";
  bool zero_out_xy_rotation = true;  ///< keep only the heading (Abs: and point down)
  bool use_wrist_rotation = false;   ///< the wrist's rotation rather than the tips' (hands)
  bool use_wrist_position = true;    ///< the wrist's position rather than the tips' midpoint (hands)
  double target_offset_x = 0.0;      ///< Abs: position offset in the base frame (m)
  double target_offset_y = 0.0;
  double target_offset_z = 0.0;
  double target_offset_roll = 90.0;  ///< Abs: rotation offset, intrinsic XYZ Euler (deg)
  double target_offset_pitch = 0.0;
  double target_offset_yaw = 0.0;
  double delta_pos_scale_factor = 10.0;  ///< Rel: output = smoothed delta * this
  double delta_rot_scale_factor = 10.0;
  double alpha_pos = 0.5;  ///< Rel: weight of the new delta in the moving average, (0, 1]
  double alpha_rot = 0.5;
};

/// Whether an input device name is a hand ("hand_*") or a controller ("controller_*").
enum class Se3InputKind { kHand, kController };
/// @throws std::exception "Unknown input device: x" (upstream's message) unless the name contains "hand" or
/// "controller".
Se3InputKind ParseSe3InputDevice(std::string_view input_device);

/// What a hand or controller gives an Se3 retargeter in one frame (positions in m, unit quaternions).
struct Se3Reading {
  bool usable = false;  ///< false: no valid grip / wrist reading this frame (hold or zero)
  Eigen::Vector3d wrist_position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond wrist_rotation = Eigen::Quaterniond::Identity();
  bool has_tips = false;  ///< hands: both the thumb and the index tip are valid
  Eigen::Vector3d thumb_position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond thumb_rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d index_position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond index_rotation = Eigen::Quaterniond::Identity();
};

class Se3AbsRetargeter final : public Node {
 public:
  static constexpr std::string_view kKind = "Se3AbsRetargeter";
  static constexpr std::string_view kEePoseOutput = "ee_pose";

  /// Live-tunable (ParameterState): rotation_offset_rpy (deg, each in [-180, 180]), position_offset_xyz (m, each
  /// in [-2, 2]), zero_out_xy_rotation, use_wrist_rotation, use_wrist_position.
  /// @throws std::exception for an unknown input_device or an out-of-range offset.
  Se3AbsRetargeter(Se3RetargeterConfig config, std::string name);

  std::string_view kind() const override { return kKind; }
  std::vector<std::string> OutputElementLabels(std::size_t output) const override;
  /// The configuration with the live parameters as last applied (compute thread).
  const Se3RetargeterConfig& config() const { return config_; }

  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) override;

 private:
  void SetRotationOffset(double roll_deg, double pitch_deg, double yaw_deg);

  Se3RetargeterConfig config_;
  Se3InputKind input_kind_;
  Eigen::Quaterniond offset_rotation_;
  std::array<float, 7> last_pose_ = {0, 0, 0, 0, 0, 0, 1};
};

class Se3RelRetargeter final : public Node {
 public:
  static constexpr std::string_view kKind = "Se3RelRetargeter";
  static constexpr std::string_view kEeDeltaOutput = "ee_delta";
  static constexpr double kPositionThreshold = 0.001;  ///< m: a smaller smoothed step is zeroed
  static constexpr double kRotationThreshold = 0.01;   ///< rad

  /// Not tunable (as upstream). @throws std::exception for an unknown input_device, a scale that is not finite, or
  /// an alpha outside (0, 1].
  Se3RelRetargeter(Se3RetargeterConfig config, std::string name);

  std::string_view kind() const override { return kKind; }
  std::vector<std::string> OutputElementLabels(std::size_t output) const override;
  const Se3RetargeterConfig& config() const { return config_; }

  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) override;

 private:
  void ClearState();

  Se3RetargeterConfig config_;
  Se3InputKind input_kind_;
  bool first_frame_ = true;
  Eigen::Vector3d smoothed_position_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d smoothed_rotation_ = Eigen::Vector3d::Zero();
  Se3Reading previous_;
};

/// Reads a present hand or controller group for the Se3 retargeters. `use_joint_valid`: take a hand joint only
/// where its valid flag is set (Abs) rather than always (Rel). A controller with an invalid grip is not usable.
Se3Reading ReadSe3Input(const GroupBuffer& input, Se3InputKind kind, bool use_joint_valid);

}  // namespace tb::retarget
