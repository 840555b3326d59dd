#pragma once

// SO101ClutchRetargeter: a motion controller drives the SO-101's end effector through a clutch, after Isaac Teleop's
// (NVIDIA/IsaacTeleop@eb2cbd57:src/python/isaacteleop/retargeters/SO101/clutch_retargeter.py). Squeezing engages:
// on the engage frame the output is exactly the home pose, and from then on it follows the controller's motion
// relative to where it was when engaged -- translation scaled by position_scale, rotation 1:1 and composed in the
// base frame (R_out = R_ctrl * R_origin^-1 * R_home). Releasing holds the last command; the next engage continues
// from it, so re-clutching lets an operator walk a small arm through a large workspace.
//
// Inputs (all optional):
//   `<input_device>`      ControllerInput (default "controller_right")
//   "measured_base_T_ee"  TransformMatrix: the follower's measured end effector in the robot base frame. Read only
//                         on the engage (latch) frame, translation only, so re-engaging starts from where the arm
//                         really is rather than where it was commanded
//   "engage_permitted"    group "engage_permitted" {bool "permitted"}: when present and false, a squeeze does not
//                         latch (it stays armed); read only on the latch frame
// Output "ee_pose": group "ee_pose" {float32 "pose"[7]} = [x, y, z, qx, qy, qz, qw], as Se3AbsRetargeter's.
//
// Per frame (reset first re-seeds the home and re-arms, then the frame is processed): an absent controller, an
// invalid pose (grip or aim, per controller_pose), a non-finite position or unusable quaternion, or anything but
// RUNNING with squeeze > squeeze_threshold releases the clutch and holds the last command. State is double; the
// float32 output is only a mirror of it, so re-latches never accumulate float32 rounding.
//
// Deviation from upstream, on purpose: a measured translation that is not finite is not latched (the last command
// is used, as when the measurement is absent); upstream would latch the NaN and command it from then on.

#include <array>
#include <string>
#include <string_view>

#include <Eigen/Geometry>

#include "retarget/graph/node.h"

namespace tb::retarget {

enum class ControllerPose { kGrip, kAim };

struct SO101ClutchConfig {
  /// The pose commanded while released before any engage: the end effector in the base frame.
  Eigen::Matrix4d home_base_T_ee = Eigen::Matrix4d::Identity();
  std::string input_device = "controller_right";
  ControllerPose controller_pose = ControllerPose::kGrip;  ///< which controller pose is the translation pivot
  double position_scale = 1.0;                             ///< > 0 and finite
  double squeeze_threshold = 0.5;                          ///< engaged while squeeze > this; in [0, 1)
};

/// Parses "grip" or "aim". @throws std::exception "controller_pose must be 'grip' or 'aim', got 'x'."
ControllerPose ParseControllerPose(std::string_view name);

/// Checks a home transform as upstream does (1e-4 tolerances): finite, bottom row [0, 0, 0, 1], R^T R = I,
/// det R = 1. @throws std::exception `<prefix>home_base_T_ee ...` naming the first rule broken ("finite",
/// "bottom row", "orthonormal", "proper rotation").
void ValidateHomeTransform(const Eigen::Matrix4d& home_base_T_ee, std::string_view prefix);

class SO101ClutchRetargeter final : public Node {
 public:
  static constexpr std::string_view kKind = "SO101ClutchRetargeter";
  static constexpr std::string_view kMeasuredInput = "measured_base_T_ee";
  static constexpr std::string_view kEngagePermittedInput = "engage_permitted";
  static constexpr std::string_view kEePoseOutput = "ee_pose";

  /// @throws std::exception for a bad controller_pose, position_scale, squeeze_threshold or home transform.
  SO101ClutchRetargeter(std::string name, SO101ClutchConfig config);

  std::string_view kind() const override { return kKind; }
  std::vector<std::string> OutputElementLabels(std::size_t output) const override;

  /// Re-seeds the commanded pose to `home_base_T_ee` and re-arms (the next engaged frame latches). Call between
  /// frames, on the compute thread. @throws std::exception for an invalid transform (the state is unchanged).
  void SetHomeBaseTEe(const Eigen::Matrix4d& home_base_T_ee);
  /// Whether the clutch is engaged: the last frame latched or followed.
  bool is_engaged() const { return engaged_; }
  /// The last commanded pose, in double.
  const Eigen::Vector3d& last_commanded_position() const { return last_position_; }
  const Eigen::Quaterniond& last_commanded_rotation() const { return last_rotation_; }

  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) override;

 private:
  void Seed(const Eigen::Matrix4d& home_base_T_ee);

  SO101ClutchConfig config_;
  Eigen::Vector3d last_position_;
  Eigen::Quaterniond last_rotation_;
  Eigen::Vector3d home_position_;   // the pose latched on the engage frame
  Eigen::Quaterniond home_rotation_;
  bool engaged_ = false;            // upstream: origin is not None
  Eigen::Vector3d origin_position_ = Eigen::Vector3d::Zero();  // the controller when engaged
  Eigen::Quaterniond origin_rotation_ = Eigen::Quaterniond::Identity();
  std::array<float, 7> last_pose_{};
};

}  // namespace tb::retarget
