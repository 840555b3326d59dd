#include "sim/mujoco/joint_action.h"

#include <algorithm>
#include <cmath>

#include "retarget/core/error.h"

namespace tb::sim {

JointAction::JointAction(const Model& model, std::vector<std::string> labels)
    : model_id_(model.id()), labels_(std::move(labels)) {
  const ActuatorMap actuators(model);
  std::vector<std::string> missing;
  for (std::size_t i = 0; i < labels_.size(); ++i) {
    TB_THROW_UNLESS(std::find(labels_.begin(), labels_.begin() + static_cast<std::ptrdiff_t>(i), labels_[i]) ==
                        labels_.begin() + static_cast<std::ptrdiff_t>(i),
                    "sim::JointAction: action label '", labels_[i], "' appears twice in ", FormatNameList(labels_));
    const JointActuator* entry = actuators.Find(labels_[i]);
    if (entry == nullptr) {
      missing.push_back(labels_[i]);
      continue;
    }
    actuator_ids_.push_back(entry->actuator_id);
    lower_.push_back(entry->ctrl_lower);
    upper_.push_back(entry->ctrl_upper);
  }
  TB_THROW_UNLESS(missing.empty(), "sim::JointAction: action labels ", FormatNameList(missing),
                  " have no position actuator in '", model.source(), "'; action labels: ", FormatNameList(labels_),
                  "; actuated joints: ", FormatNameList(actuators.joint_names()));
}

ActionApplyResult JointAction::Apply(std::span<const double> action, Data& data, std::span<double> excess) const {
  TB_THROW_UNLESS(action.size() == labels_.size(), "sim::JointAction::Apply(): action size: expected ",
                  labels_.size(), ", got ", action.size());
  TB_THROW_UNLESS(excess.empty() || excess.size() == labels_.size(), "sim::JointAction::Apply(): excess has ",
                  excess.size(), " entries; expected none or ", labels_.size());
  TB_DEMAND(data.model_id() == model_id_);
  ActionApplyResult result;
  for (std::size_t i = 0; i < action.size(); ++i) {
    const double value = action[i];
    if (!excess.empty()) excess[i] = 0.0;
    if (!std::isfinite(value)) {
      ++result.non_finite;
      continue;
    }
    const double clamped = std::clamp(value, lower_[i], upper_[i]);
    if (clamped != value) {
      ++result.clamped;
      if (!excess.empty()) excess[i] = value - clamped;
    }
    data.ctrl(actuator_ids_[i]) = clamped;
  }
  return result;
}

}  // namespace tb::sim
