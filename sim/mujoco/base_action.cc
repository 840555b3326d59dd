#include "sim/mujoco/base_action.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string_view>
#include <vector>

#include <mujoco/mujoco.h>

#include "retarget/core/error.h"

namespace tb::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::vector<std::string> Names(const mjModel* m, int count, const int* addresses) {
  std::vector<std::string> names;
  for (int i = 0; i < count; ++i) names.emplace_back(m->names + addresses[i]);
  return names;
}

const char* JointTypeName(int type) {
  switch (type) {
    case mjJNT_FREE: return "free";
    case mjJNT_BALL: return "ball";
    case mjJNT_SLIDE: return "slide";
    case mjJNT_HINGE: return "hinge";
    default: return "unknown";
  }
}

// The joint called `name`, of type `type`; `role` says what it is for, in messages.
int ResolveJoint(const Model& model, const std::string& name, int type, std::string_view role) {
  const mjModel* m = model.raw();
  const int id = mj_name2id(m, mjOBJ_JOINT, name.c_str());
  TB_THROW_UNLESS(id >= 0, "sim::BaseAction: '", model.source(), "' has no joint '", name, "' (the base's ", role,
                  ", a ", JointTypeName(type), "); joints: ", FormatNameList(Names(m, m->njnt, m->name_jntadr)));
  TB_THROW_UNLESS(m->jnt_type[id] == type, "sim::BaseAction: '", model.source(), "': joint '", name, "' (the base's ",
                  role, ") is a ", JointTypeName(m->jnt_type[id]), " joint; expected a ", JointTypeName(type));
  return id;
}

// The actuator called `name`, which must drive joint `joint` (id) directly.
int ResolveActuator(const Model& model, const std::string& name, int joint, std::string_view kind) {
  const mjModel* m = model.raw();
  const std::string joint_name = m->names + m->name_jntadr[joint];
  const int id = mj_name2id(m, mjOBJ_ACTUATOR, name.c_str());
  TB_THROW_UNLESS(id >= 0, "sim::BaseAction: '", model.source(), "' has no actuator '", name, "' (expected a ", kind,
                  " actuator on joint '", joint_name, "'); actuators: ",
                  FormatNameList(Names(m, m->nu, m->name_actuatoradr)));
  TB_THROW_UNLESS(m->actuator_trntype[id] == mjTRN_JOINT && m->actuator_trnid[2 * id] == joint, "sim::BaseAction: '",
                  model.source(), "': actuator '", name, "' does not drive joint '", joint_name,
                  "'; expected a ", kind, " actuator on it");
  return id;
}

}  // namespace

BaseAction::BaseAction(const Model& model, BaseActionConfig config)
    : model_id_(model.id()), config_(std::move(config)) {
  const mjModel* m = model.raw();
  const int x = ResolveJoint(model, config_.x_joint, mjJNT_SLIDE, "x slide");
  const int y = ResolveJoint(model, config_.y_joint, mjJNT_SLIDE, "y slide");
  const int yaw = ResolveJoint(model, config_.yaw_joint, mjJNT_HINGE, "yaw hinge");
  const int hip = ResolveJoint(model, config_.hip_joint, mjJNT_SLIDE, "hip-height slide");
  const std::array<int, 4> joints = {x, y, yaw, hip};
  actuators_ = {ActuatorId{ResolveActuator(model, config_.x_actuator, x, "velocity")},
                ActuatorId{ResolveActuator(model, config_.y_actuator, y, "velocity")},
                ActuatorId{ResolveActuator(model, config_.yaw_actuator, yaw, "velocity")},
                ActuatorId{ResolveActuator(model, config_.hip_actuator, hip, "position")}};
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const int a = actuators_[i].value;
    const bool limited = m->actuator_ctrllimited[a] != 0;
    lower_[i] = limited ? m->actuator_ctrlrange[2 * a] : -kInf;
    upper_[i] = limited ? m->actuator_ctrlrange[2 * a + 1] : kInf;
  }
  x_qpos_ = QposAddress{m->jnt_qposadr[x]};
  y_qpos_ = QposAddress{m->jnt_qposadr[y]};
  yaw_qpos_ = QposAddress{m->jnt_qposadr[yaw]};
  hip_qpos_ = QposAddress{m->jnt_qposadr[hip]};
  x_dof_ = DofAddress{m->jnt_dofadr[x]};
  y_dof_ = DofAddress{m->jnt_dofadr[y]};
  yaw_dof_ = DofAddress{m->jnt_dofadr[yaw]};
  const bool hip_limited = m->jnt_limited[hip] != 0;
  hip_lower_ = hip_limited ? m->jnt_range[2 * hip] : -kInf;
  hip_upper_ = hip_limited ? m->jnt_range[2 * hip + 1] : kInf;
}

void BaseAction::Hold(Data& data) {
  TB_DEMAND(data.model_id() == model_id_);
  held_ = {0.0, 0.0, 0.0, data.qpos(hip_qpos_)};
  ActionApplyResult ignored;
  Write(data, ignored);
}

void BaseAction::PlaceAtHipHeight(const Model& model, double hip_height, Data& data) const {
  TB_DEMAND(data.model_id() == model_id_ && model.id() == model_id_);
  if (std::isfinite(hip_height)) {
    const double hip = std::clamp(hip_height, hip_lower_, hip_upper_);
    data.qpos(hip_qpos_) = hip;
    data.ctrl(actuators_[3]) = std::clamp(hip, lower_[3], upper_[3]);
  }
  std::span<double> qvel = data.qvel();
  std::fill(qvel.begin(), qvel.end(), 0.0);
  for (std::size_t i = 0; i < 3; ++i) data.ctrl(actuators_[i]) = 0.0;
  Forward(model, data);
}

ActionApplyResult BaseAction::Apply(std::span<const double> action, Data& data) {
  TB_THROW_UNLESS(action.size() == kSize, "sim::BaseAction::Apply(): action size: expected ", kSize,
                  " [vel_x, vel_y, rot_vel_z, hip_height], got ", action.size());
  TB_DEMAND(data.model_id() == model_id_);
  ActionApplyResult result;
  for (std::size_t i = 0; i < kSize; ++i) {
    if (std::isfinite(action[i])) {
      held_[i] = action[i];
    } else {
      ++result.non_finite;
    }
  }
  Write(data, result);
  return result;
}

ActionApplyResult BaseAction::Refresh(Data& data) {
  TB_DEMAND(data.model_id() == model_id_);
  ActionApplyResult result;
  Write(data, result);
  return result;
}

void BaseAction::Write(Data& data, ActionApplyResult& result) {
  const double yaw = data.qpos(yaw_qpos_);
  const double c = std::cos(yaw);
  const double s = std::sin(yaw);
  const std::array<double, 4> wanted = {c * held_[0] - s * held_[1], s * held_[0] + c * held_[1], held_[2],
                                        held_[3]};
  std::array<double, 4> written{};
  for (std::size_t i = 0; i < wanted.size(); ++i) {
    written[i] = std::clamp(wanted[i], lower_[i], upper_[i]);
    if (written[i] != wanted[i]) ++result.clamped;
    data.ctrl(actuators_[i]) = written[i];
  }
  // Back into the base frame at the same yaw: what the actuators were actually told, clamping included.
  commanded_ = {c * written[0] + s * written[1], -s * written[0] + c * written[1], written[2], written[3]};
}

BaseVector BaseAction::Measure(const Data& data) const {
  TB_DEMAND(data.model_id() == model_id_);
  const double yaw = data.qpos(yaw_qpos_);
  const double c = std::cos(yaw);
  const double s = std::sin(yaw);
  const double vx = data.qvel(x_dof_);
  const double vy = data.qvel(y_dof_);
  return {c * vx + s * vy, -s * vx + c * vy, data.qvel(yaw_dof_), data.qpos(hip_qpos_)};
}

std::array<double, 3> BaseAction::Pose2d(const Data& data) const {
  TB_DEMAND(data.model_id() == model_id_);
  return {data.qpos(x_qpos_), data.qpos(y_qpos_), data.qpos(yaw_qpos_)};
}

}  // namespace tb::sim
