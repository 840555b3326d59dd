#include "sim/mujoco/task_action.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <mujoco/mujoco.h>

#include "retarget/core/error.h"
#include "sim/mujoco/actuators.h"

namespace tb::sim {
namespace {

// [qx, qy, qz, qw] -> normalized MuJoCo wxyz; zero when the input is (near) zero or not finite.
std::array<double, 4> NormalizedWxyz(double x, double y, double z, double w) {
  const double norm = std::sqrt(x * x + y * y + z * z + w * w);
  if (!(norm > 1e-9) || !std::isfinite(norm)) return {0, 0, 0, 0};
  return {w / norm, x / norm, y / norm, z / norm};
}

}  // namespace

TaskAction::TaskAction(const Model& model, TaskActionConfig config)
    : model_id_(model.id()), config_(std::move(config)), ik_(model, config_.ik) {
  TB_THROW_UNLESS(config_.workspace_scale > 0 && std::isfinite(config_.workspace_scale),
                  "sim::TaskAction: workspace_scale must be > 0, got ", config_.workspace_scale);
  const Pose& X_FL = config_.X_FL;
  for (const double value : X_FL) TB_THROW_UNLESS(std::isfinite(value), "sim::TaskAction: X_FL must be finite");
  quat_FL_ = NormalizedWxyz(X_FL[3], X_FL[4], X_FL[5], X_FL[6]);
  TB_THROW_UNLESS(quat_FL_[0] != 0 || quat_FL_[1] != 0 || quat_FL_[2] != 0 || quat_FL_[3] != 0,
                  "sim::TaskAction: X_FL has a zero quaternion");
  const auto& t = config_.quat_tool;
  quat_tool_ = NormalizedWxyz(t[0], t[1], t[2], t[3]);
  TB_THROW_UNLESS(quat_tool_[0] != 0 || quat_tool_[1] != 0 || quat_tool_[2] != 0 || quat_tool_[3] != 0,
                  "sim::TaskAction: quat_tool is zero");

  const ActuatorMap actuators(model);
  for (const std::string& joint : ik_.joint_names()) {
    const JointActuator& entry = actuators.Get(joint);
    arm_actuator_ids_.push_back(entry.actuator_id);
    arm_ctrl_lower_.push_back(entry.ctrl_lower);
    arm_ctrl_upper_.push_back(entry.ctrl_upper);
  }
  if (!config_.gripper_joint.empty()) {
    const JointActuator& gripper = actuators.Get(config_.gripper_joint);
    TB_THROW_UNLESS(std::isfinite(gripper.ctrl_lower) && std::isfinite(gripper.ctrl_upper),
                    "sim::TaskAction: the gripper actuator on '", config_.gripper_joint, "' has no ctrlrange");
    has_gripper_ = true;
    gripper_actuator_id_ = gripper.actuator_id;
    gripper_open_ = config_.gripper_open_at_upper ? gripper.ctrl_upper : gripper.ctrl_lower;
    gripper_closed_ = config_.gripper_open_at_upper ? gripper.ctrl_lower : gripper.ctrl_upper;
  }
  // Until Seed(): the middle of each joint's range (0 when unlimited).
  for (std::size_t i = 0; i < ik_.num_joints(); ++i) {
    const double lower = ik_.lower_limits()[i], upper = ik_.upper_limits()[i];
    q_.push_back(std::isfinite(lower) && std::isfinite(upper) ? 0.5 * (lower + upper) : 0.0);
  }
}

void TaskAction::Seed(const Data& data) {
  TB_DEMAND(data.model_id() == model_id_);
  ik_.SetBackground(data);
  for (std::size_t i = 0; i < q_.size(); ++i) {
    q_[i] = std::clamp(data.qpos(ik_.qpos_addresses()[i]), ik_.lower_limits()[i], ik_.upper_limits()[i]);
  }
}

Pose TaskAction::MapLeaderPose(std::span<const double> X_LE) const {
  TB_THROW_UNLESS(X_LE.size() >= 7, "sim::TaskAction::MapLeaderPose(): expected 7 entries, got ", X_LE.size());
  const double s = config_.workspace_scale;
  const mjtNum p_LE[3] = {s * X_LE[0], s * X_LE[1], s * X_LE[2]};
  mjtNum p_FE[3];
  mju_rotVecQuat(p_FE, p_LE, quat_FL_.data());
  const std::array<double, 4> quat_LE = NormalizedWxyz(X_LE[3], X_LE[4], X_LE[5], X_LE[6]);
  mjtNum quat_FE[4], quat_FT[4];
  mju_mulQuat(quat_FE, quat_FL_.data(), quat_LE.data());
  mju_mulQuat(quat_FT, quat_FE, quat_tool_.data());
  if (quat_FT[0] < 0) {
    for (mjtNum& c : quat_FT) c = -c;
  }
  const Pose& X_FL = config_.X_FL;
  return {X_FL[0] + p_FE[0], X_FL[1] + p_FE[1], X_FL[2] + p_FE[2], quat_FT[1], quat_FT[2], quat_FT[3], quat_FT[0]};
}

double TaskAction::MapGripper(double command) const {
  double closedness = command;
  if (config_.gripper_input == GripperInput::kSigned) closedness = 0.5 * (command + 1.0);
  if (config_.gripper_input == GripperInput::kOpenSigned) closedness = 0.5 * (1.0 - command);
  closedness = std::clamp(closedness, 0.0, 1.0);
  return gripper_open_ + closedness * (gripper_closed_ - gripper_open_);
}

TaskActionResult TaskAction::Apply(std::span<const double> action, Data& data) {
  TB_THROW_UNLESS(action.size() == action_size(), "sim::TaskAction::Apply(): action size: expected ",
                  action_size(), " ([x, y, z, qx, qy, qz, qw", has_gripper_ ? ", gripper]" : "]", "), got ",
                  action.size());
  TB_DEMAND(data.model_id() == model_id_);
  TaskActionResult result;
  result.gripper_ctrl = std::numeric_limits<double>::quiet_NaN();

  bool pose_finite = true;
  for (std::size_t i = 0; i < 7; ++i) pose_finite = pose_finite && std::isfinite(action[i]);
  if (pose_finite) {
    result.X_FT = MapLeaderPose(action.first(7));
    result.ik = ik_.Solve(result.X_FT, q_);
    if (result.ik.status != IkStatus::kInvalidTarget) {
      for (std::size_t i = 0; i < q_.size(); ++i) {
        const double target = std::clamp(q_[i], arm_ctrl_lower_[i], arm_ctrl_upper_[i]);
        if (target != q_[i]) ++result.apply.clamped;
        data.ctrl(arm_actuator_ids_[i]) = target;
      }
    }
  } else {
    result.ik.status = IkStatus::kInvalidTarget;
    result.apply.non_finite += 1;
  }
  if (has_gripper_) {
    if (std::isfinite(action[7])) {
      result.gripper_ctrl = MapGripper(action[7]);
      data.ctrl(gripper_actuator_id_) = result.gripper_ctrl;
    } else {
      result.apply.non_finite += 1;
    }
  }
  return result;
}

}  // namespace tb::sim
