#include "sim/mujoco/actuators.h"

#include <limits>

#include <mujoco/mujoco.h>

#include "retarget/core/error.h"
#include "sim/mujoco/position_actuator.h"

namespace tb::sim {

ActuatorMap::ActuatorMap(const Model& model) : source_(model.source()) {
  const mjModel* m = model.raw();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (int a = 0; a < m->nu; ++a) {
    if (!internal::IsJointPositionActuator(m, a)) continue;
    JointActuator entry;
    const int joint = m->actuator_trnid[2 * a];
    entry.actuator_id = ActuatorId{a};
    entry.joint_id = JointId{joint};
    entry.joint_name = m->names + m->name_jntadr[joint];
    entry.actuator_name = m->names + m->name_actuatoradr[a];
    entry.qpos_address = QposAddress{m->jnt_qposadr[joint]};
    entry.dof_address = DofAddress{m->jnt_dofadr[joint]};
    const bool ctrl_limited = m->actuator_ctrllimited[a] != 0;
    entry.ctrl_lower = ctrl_limited ? m->actuator_ctrlrange[2 * a] : -kInf;
    entry.ctrl_upper = ctrl_limited ? m->actuator_ctrlrange[2 * a + 1] : kInf;
    const bool joint_limited = m->jnt_limited[joint] != 0;
    entry.joint_lower = joint_limited ? m->jnt_range[2 * joint] : -kInf;
    entry.joint_upper = joint_limited ? m->jnt_range[2 * joint + 1] : kInf;
    TB_THROW_UNLESS(Find(entry.joint_name) == nullptr, "sim::ActuatorMap: '", source_,
                    "' has more than one position actuator on joint '", entry.joint_name, "'");
    actuators_.push_back(std::move(entry));
  }
}

std::vector<std::string> ActuatorMap::joint_names() const {
  std::vector<std::string> names;
  names.reserve(actuators_.size());
  for (const JointActuator& entry : actuators_) names.push_back(entry.joint_name);
  return names;
}

const JointActuator* ActuatorMap::Find(std::string_view joint_name) const {
  for (const JointActuator& entry : actuators_) {
    if (entry.joint_name == joint_name) return &entry;
  }
  return nullptr;
}

const JointActuator& ActuatorMap::Get(std::string_view joint_name) const {
  const JointActuator* entry = Find(joint_name);
  TB_THROW_UNLESS(entry != nullptr, "sim::ActuatorMap::Get(): '", source_, "' has no position actuator on joint '",
                  joint_name, "'; actuated joints: ", FormatNameList(joint_names()));
  return *entry;
}

}  // namespace tb::sim
