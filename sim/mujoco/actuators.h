#pragma once

// ActuatorMap: joint name -> the position actuator that drives it, resolved once at set-up (look names up once and
// cache ids and control ranges, as MuJoCo's simulate caches jnt_qposadr_ and actuator_ctrlrange_).

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sim/mujoco/model.h"

namespace tb::sim {

/// One position actuator on a single joint.
struct JointActuator {
  std::string joint_name;     ///< the MuJoCo joint it drives
  std::string actuator_name;  ///< its own name (may be empty in the file)
  ActuatorId actuator_id;     ///< index into ctrl
  JointId joint_id;           ///< MuJoCo joint id
  QposAddress qpos_address;   ///< the joint's position in qpos
  DofAddress dof_address;     ///< the joint's position in qvel
  double ctrl_lower = 0.0;    ///< ctrlrange, rad or m (-inf/+inf when the actuator is not ctrl-limited)
  double ctrl_upper = 0.0;
  double joint_lower = 0.0;   ///< joint range, rad or m (-inf/+inf when the joint is not limited)
  double joint_upper = 0.0;
};

/// Every position actuator of a model with a joint transmission, by joint name. Immutable after construction.
class ActuatorMap {
 public:
  /// Scans `model`'s actuators: a <position> actuator (fixed gain, affine bias -kp) on a joint.
  explicit ActuatorMap(const Model& model);

  std::size_t size() const { return actuators_.size(); }
  /// In actuator-id order.
  const std::vector<JointActuator>& actuators() const { return actuators_; }
  /// The joint names, in actuator-id order.
  std::vector<std::string> joint_names() const;

  /// The actuator on joint `joint_name`, or none.
  const JointActuator* Find(std::string_view joint_name) const;
  /// @throws std::exception naming the model and listing the actuated joints if there is none.
  const JointActuator& Get(std::string_view joint_name) const;

  /// The model's source, for messages.
  const std::string& source() const { return source_; }

 private:
  std::string source_;
  std::vector<JointActuator> actuators_;
};

}  // namespace tb::sim
