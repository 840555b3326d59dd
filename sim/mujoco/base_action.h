#pragma once

// The mobile-base action adapter: a root command [vel_x, vel_y, rot_vel_z, hip_height] -> the velocity actuators of
// a planar base and the position actuator of its hip slide (scenes/mobile_base.xml).
//
// The velocities are in the base's own frame, as Isaac Teleop's locomotion retargeters emit them (x forward, y left,
// yaw rate about z; NVIDIA/IsaacTeleop@eb2cbd57:src/python/isaacteleop/retargeters/locomotion_retargeter.py). The
// base's slides move along the world's x and y, so every tick the linear part is turned into the world by the
// base's current yaw psi:
//
//   ctrl_x = cos(psi) vel_x - sin(psi) vel_y      ctrl_y = sin(psi) vel_x + cos(psi) vel_y
//   ctrl_yaw = rot_vel_z                          ctrl_hip = hip_height
//
// each clamped to its actuator's ctrlrange. The command holds between actions; Refresh() re-turns it by the yaw the
// base has now, so a base that keeps turning keeps driving "forward" along its own x.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "sim/mujoco/joint_action.h"
#include "sim/mujoco/model.h"

namespace tb::sim {

/// The joints and actuators of the base; the defaults are scenes/mobile_base.xml's.
struct BaseActionConfig {
  std::string x_joint = "base_x";        ///< slide along the world's x
  std::string y_joint = "base_y";        ///< slide along the world's y
  std::string yaw_joint = "base_yaw";    ///< hinge about the world's z
  std::string hip_joint = "hip_height";  ///< vertical slide; its value is the hip height (m)
  std::string x_actuator = "base_x_vel";      ///< velocity actuator on x_joint (m/s)
  std::string y_actuator = "base_y_vel";      ///< velocity actuator on y_joint (m/s)
  std::string yaw_actuator = "base_yaw_vel";  ///< velocity actuator on yaw_joint (rad/s)
  std::string hip_actuator = "hip_height_pos";  ///< position actuator on hip_joint (m)
};

/// A base velocity and height: [vel_x, vel_y, rot_vel_z, hip_height] (m/s, m/s, rad/s, m), base frame.
using BaseVector = std::array<double, 4>;

/// Maps a root command onto a planar base. Resolved once; holds no pointer to the model.
class BaseAction {
 public:
  /// Entries Apply() expects: [vel_x, vel_y, rot_vel_z, hip_height].
  static constexpr std::size_t kSize = 4;

  /// @throws std::exception naming the model and the missing joint or actuator (listing the model's), a joint of the
  ///         wrong type (slides for x, y and hip, a hinge for yaw) or an actuator that does not drive its joint.
  BaseAction(const Model& model, BaseActionConfig config = {});

  const BaseActionConfig& config() const { return config_; }

  /// Forgets the command (velocities 0) and holds the hip where it is: writes ctrl so that the base starts still.
  /// Call after every reset. Does not allocate.
  void Hold(Data& data);

  /// Places the base at rest with its hip at `hip_height` clamped to the hip joint's range (where it is if not
  /// finite), its hip target there too; x, y and yaw stay. Runs mj_forward. @pre `model` is the adapter's.
  void PlaceAtHipHeight(const Model& model, double hip_height, Data& data) const;

  /// Takes a new command: finite entries replace the held ones (non-finite ones are skipped and counted: the entry
  /// keeps its previous value), then writes ctrl as Refresh(). Does not allocate.
  /// @pre `data` was made for the same model (checked; aborts otherwise, see model.h's error policy).
  /// @throws std::exception if action.size() != 4 ("expected 4, got N").
  ActionApplyResult Apply(std::span<const double> action, Data& data);

  /// Writes the held command into ctrl, turned by the base's current yaw, clamped to each ctrlrange (counted in
  /// the result). Does not allocate.
  ActionApplyResult Refresh(Data& data);

  /// The command the last write put into ctrl, in the base frame at the yaw it was turned by (after clamping):
  /// [vel_x, vel_y, rot_vel_z, hip_height].
  const BaseVector& commanded() const { return commanded_; }

  /// The base's velocity in its own frame (the slides' world velocity turned back by the current yaw), its yaw rate
  /// and the hip height, from `data`: [vel_x, vel_y, rot_vel_z, hip_height]. Does not allocate.
  BaseVector Measure(const Data& data) const;

  /// The base's world pose from `data`: [x, y, yaw] (m, m, rad).
  std::array<double, 3> Pose2d(const Data& data) const;

  /// The hip joint's range (m).
  double hip_lower() const { return hip_lower_; }
  double hip_upper() const { return hip_upper_; }

 private:
  void Write(Data& data, ActionApplyResult& result);

  std::uint64_t model_id_;
  BaseActionConfig config_;
  QposAddress x_qpos_, y_qpos_, yaw_qpos_, hip_qpos_;
  DofAddress x_dof_, y_dof_, yaw_dof_;
  std::array<ActuatorId, 4> actuators_{};  // x, y, yaw, hip
  std::array<double, 4> lower_{};          // ctrlrange per actuator (+-inf when not ctrl-limited)
  std::array<double, 4> upper_{};
  double hip_lower_ = 0.0;
  double hip_upper_ = 0.0;
  BaseVector held_{};       // the command, base frame
  BaseVector commanded_{};  // what the last write commanded, base frame, after clamping
};

}  // namespace tb::sim
