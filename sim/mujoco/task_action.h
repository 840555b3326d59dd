#pragma once

// The task-space action adapter: an ee_pose action [x, y, z, qx, qy, qz, qw] (+ gripper) in the leader's base
// frame L -> the follower's base frame F (X_FL and a workspace scale, for cross-embodiment) -> damped-least-squares
// IK on the follower's end-effector site -> position-actuator targets.
//
//   p_FT = p_FL + s · R_FL · p_LE        R_FT = R_FL · R_LE · R_EE'
//
// where E is the leader's end-effector frame, s the workspace scale and R_EE' an optional fixed rotation from the
// leader's end-effector frame to the follower's site frame (identity when both robots use the same convention, as
// the SO-101 leader URDF's gripper_frame_link and the follower's "ee" site do). The follower base F is the MuJoCo
// world frame (both scenes put the robot base at the world origin).

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "sim/mujoco/ik.h"
#include "sim/mujoco/joint_action.h"
#include "sim/mujoco/model.h"

namespace tb::sim {

/// How the gripper entry of the action is scaled.
enum class GripperInput {
  kClosedness,  ///< [0, 1]: 0 open, 1 closed
  kSigned,      ///< [-1, 1]: -1 open, 1 closed
  kOpenSigned   ///< [-1, 1]: -1 closed, 1 open (Isaac Teleop's GripperRetargeter, Isaac Lab's binary gripper)
};

struct TaskActionConfig {
  IkConfig ik;
  /// The joint of the gripper's position actuator; empty: the action has no gripper entry (7 entries).
  std::string gripper_joint{"gripper"};
  GripperInput gripper_input{GripperInput::kClosedness};
  /// Whether the upper end of the gripper actuator's ctrlrange is the open end (true for the SO-101 jaw and the
  /// Panda fingers).
  bool gripper_open_at_upper{true};
  /// X_FL: pose of the leader base L in the follower base F, [x, y, z, qx, qy, qz, qw] (m; scalar last).
  Pose X_FL{0, 0, 0, 0, 0, 0, 1};
  /// Workspace scale s applied to leader positions before X_FL (dimensionless, > 0).
  double workspace_scale{1.0};
  /// R_EE': the follower site's orientation in the leader end-effector frame, [qx, qy, qz, qw].
  std::array<double, 4> quat_tool{0, 0, 0, 1};
};

/// What one tick of the task-space adapter did.
struct TaskActionResult {
  IkResult ik;                 ///< the IK residual: position (m) and orientation (rad), and the status
  ActionApplyResult apply;     ///< clamping of the joint targets written to ctrl
  Pose X_FT{};             ///< the commanded site pose in the follower frame (after X_FL and scale)
  double gripper_ctrl = 0.0;   ///< the gripper actuator target written (rad or m); NaN if none
};

/// Task-space adapter for one follower model. Keeps a pointer to the model: the Model must outlive it.
class TaskAction {
 public:
  /// @throws std::exception as DifferentialIk, if a solver joint has no position actuator, if gripper_joint has
  ///         none (listing the actuated joints), or if workspace_scale <= 0 or X_FL's quaternion is zero.
  TaskAction(const Model& model, TaskActionConfig config);

  const TaskActionConfig& config() const { return config_; }
  /// Entries Apply() expects: 8 with a gripper, 7 without.
  std::size_t action_size() const { return has_gripper_ ? 8 : 7; }
  const DifferentialIk& ik() const { return ik_; }

  /// Warm-starts the solver from the follower's current joint positions and sets the background configuration
  /// (free objects, the gripper). Call once before the first Apply and after any reset. Does not allocate.
  void Seed(const Data& data);

  /// Maps the leader pose, solves IK from the previous solution and writes the arm targets and the gripper target
  /// to data.ctrl. A non-finite pose leaves the arm targets unchanged (ik.status = kInvalidTarget); a non-finite
  /// gripper entry leaves the gripper target unchanged. Writes ctrl even when IK does not converge (the best
  /// joint positions found): the residual says how far off it is. Does not allocate.
  /// @pre `data` was made for the same model (checked; aborts otherwise, see model.h's error policy).
  /// @throws std::exception if action.size() != action_size().
  TaskActionResult Apply(std::span<const double> action, Data& data);

  /// X_FT for a leader end-effector pose X_LE (the first 7 action entries).
  Pose MapLeaderPose(std::span<const double> X_LE) const;
  /// The gripper actuator target for a gripper command, clamped to the ctrlrange. @pre a gripper is configured.
  double MapGripper(double command) const;

  /// The IK solution of the last Apply (or the seed), in ik().joint_names() order.
  std::span<const double> joint_solution() const { return q_; }

 private:
  std::uint64_t model_id_;
  TaskActionConfig config_;
  DifferentialIk ik_;
  std::vector<double> q_;
  std::vector<ActuatorId> arm_actuator_ids_;
  std::vector<double> arm_ctrl_lower_;
  std::vector<double> arm_ctrl_upper_;
  bool has_gripper_ = false;
  ActuatorId gripper_actuator_id_;  // set when has_gripper_
  double gripper_open_ = 0.0;
  double gripper_closed_ = 0.0;
  std::array<double, 4> quat_FL_{1, 0, 0, 0};   // w, x, y, z (normalized)
  std::array<double, 4> quat_tool_{1, 0, 0, 0};  // w, x, y, z (normalized)
};

}  // namespace tb::sim
