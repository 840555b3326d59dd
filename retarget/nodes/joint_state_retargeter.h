#pragma once

// JointStateRetargeter: maps a leader device's joints onto a robot action (retargeting-behaviour.md §2.3-2.4).
//
// Joint mode: each target joint is `offset + sign * scale * device_value`, where the device joint is the first
// joint_map entry that maps to the target, else the device joint of the target's own name. An absent input holds
// the last targets; a reset clears them to zero (and a present frame on the reset frame still emits live values).
// The execution state is ignored, as upstream: a STOPPED frame still mirrors.
//
// Every scale, offset and sign is also a live-tunable parameter named "scale.<target>", "offset.<target>" and
// "sign.<target>".
//
// Deviations from upstream, on purpose (each is a silent 0.0 or a silent typo upstream):
//   - a target with no device joint to feed it is a construction error (upstream emits 0.0 for ever);
//   - joint_map keys must be device joints and values must be targets; scale/offset/sign keys must be targets;
//   - held values are kept in double precision (upstream stores them as float32, so 0.1 comes back 0.1000000015).
//
// ee_pose mode (URDF forward kinematics) is specified in issue 3 and not built yet: asking for it is an error.

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "retarget/graph/node.h"

namespace tb::retarget {

enum class JointStateRetargeterMode { kJoint, kEePose };

/// Parses "joint" or "ee_pose". @throws std::exception otherwise.
JointStateRetargeterMode ParseJointStateRetargeterMode(std::string_view mode);

struct JointStateRetargeterConfig {
  /// The device's joints, in the order of the source's joint_names (checked at connect time).
  std::vector<std::string> device_joints;
  /// The robot joints to emit; empty means device_joints.
  std::vector<std::string> target_joints;
  /// device joint -> target joint overrides, in order (the first entry for a target wins).
  std::vector<std::pair<std::string, std::string>> joint_map;
  /// Per-target affine coefficients; a missing entry means scale 1, offset 0, sign +1.
  std::map<std::string, double> scale;
  std::map<std::string, double> offset;
  std::map<std::string, double> sign;

  // ee_pose mode (issue 3).
  std::optional<std::string> urdf_path;
  std::optional<std::string> ee_link;
  std::string gripper_joint = "gripper";
  std::optional<double> gripper_open;
  std::optional<double> gripper_close;
  bool clutch = false;
};

class JointStateRetargeter final : public Node {
 public:
  static constexpr std::string_view kKind = "JointStateRetargeter";
  static constexpr std::string_view kJointsInput = "joints";
  static constexpr std::string_view kJointTargetsOutput = "joint_targets";

  /// @throws std::exception on an invalid configuration, naming the node and the offending joint.
  JointStateRetargeter(std::string name, JointStateRetargeterMode mode, JointStateRetargeterConfig config);

  std::string_view kind() const override { return kKind; }
  JointStateRetargeterMode mode() const { return mode_; }
  const std::vector<std::string>& target_joints() const { return targets_; }

  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) override;

 private:
  struct TargetMapping {
    std::size_t device_index;  // slot of the "joints" input feeding this target
    double scale;
    double offset;
    double sign;
  };

  JointStateRetargeterMode mode_;
  std::vector<std::string> device_joints_;
  std::vector<std::string> targets_;
  std::vector<TargetMapping> mappings_;  // per target; scale/offset/sign are kept in sync with the parameters
  std::vector<double> last_targets_;
};

}  // namespace tb::retarget
