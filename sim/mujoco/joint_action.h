#pragma once

// The joint-target action adapter: an action vector whose entries are labelled with joint names (the
// OutputCombiner's "action" in joint mode) -> the position actuators on those joints.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "sim/mujoco/actuators.h"
#include "sim/mujoco/model.h"

namespace tb::sim {

/// What one Apply() did.
struct ActionApplyResult {
  std::size_t clamped = 0;     ///< entries outside the actuator's ctrlrange, written clamped to it
  std::size_t non_finite = 0;  ///< NaN or infinite entries, not written (the actuator keeps its previous target)
};

/// Maps action entries to position actuators by joint name, resolved once.
class JointAction {
 public:
  /// @param model   the follower
  /// @param labels  the joint name of each action entry, in action order
  /// @throws std::exception if a label has no position actuator on a joint of that name, or a label repeats; the
  ///         message lists the labels with no actuator, all action labels and all actuated joints.
  JointAction(const Model& model, std::vector<std::string> labels);

  const std::vector<std::string>& labels() const { return labels_; }
  std::size_t size() const { return labels_.size(); }
  /// The actuator id (index into ctrl) of action entry i.
  const std::vector<ActuatorId>& actuator_ids() const { return actuator_ids_; }

  /// Writes action[i] (rad or m) to ctrl[actuator_ids()[i]], clamped to the ctrlrange; non-finite entries are
  /// skipped and counted. When `excess` is given (size() entries), excess[i] is how far action[i] lay beyond its
  /// range: action - upper above it, action - lower (negative) below it, 0 inside it or when not finite.
  /// Does not allocate.
  /// @pre `data` was made for the same model (checked; aborts otherwise, see model.h's error policy).
  /// @throws std::exception if action.size() != size() ("expected N, got M") or excess is neither empty nor size()
  ///         long.
  ActionApplyResult Apply(std::span<const double> action, Data& data, std::span<double> excess = {}) const;

 private:
  std::uint64_t model_id_;
  std::vector<std::string> labels_;
  std::vector<ActuatorId> actuator_ids_;
  std::vector<double> lower_;
  std::vector<double> upper_;
};

}  // namespace tb::sim
