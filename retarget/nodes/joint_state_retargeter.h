#pragma once

// JointStateRetargeter: maps a leader device's joints onto a robot action (as upstream's, NVIDIA/IsaacTeleop@eb2cbd57:
// src/python/isaacteleop/retargeters/joint_space/joint_state_retargeter.py).
//
// Joint mode: each target joint is `offset + sign * scale * device_value`, where the device joint is the first
// joint_map entry that maps to the target, else the device joint of the target's own name. An absent input holds
// the last targets; a reset clears them to zero (and a present frame on the reset frame still emits live values).
// The execution state is ignored, as upstream: a STOPPED frame still mirrors.
//
// Every scale, offset and sign is also a live-tunable parameter named "scale.<target>", "offset.<target>" and
// "sign.<target>".
//
// ee_pose mode: the device joints drive URDF forward kinematics (tb::kin, urdfdom + Eigen), and the node emits the
// pose of ee_link as "ee_pose" [x, y, z, qx, qy, qz, qw] (float32) plus "gripper_command" (the gripper joint,
// normalised to closedness in [0, 1] between gripper_open and gripper_close when both are set and differ, clamped;
// raw otherwise; 0 if the gripper joint is not a device joint). URDF joints the device does not name stay at 0.
// With clutch on, the position is rebased around the FK position latched on the first RUNNING frame, onto a home:
// the translation of the optional "robot_ee_pos" input (world_T_ee) on that frame, else the latched position
// itself. The orientation is always the absolute FK orientation, as upstream. Tunable: "gripper_open",
// "gripper_close", "gripper_normalize" (whether to normalise) and "clutch".
//
// Deviations from upstream, on purpose (each is a silent 0.0, a silent typo or a jump upstream):
//   - a target with no device joint to feed it is a construction error (upstream emits 0.0 for ever), unless it has an
//     explicit `offset`: then it is a constant target that emits its offset (upstream's own test of a constant
//     joint works that way);
//   - joint_map keys must be device joints and values must be targets; scale/offset/sign keys must be targets;
//   - held values are kept in double precision (upstream stores them as float32, so 0.1 comes back 0.1000000015);
//   - ee_pose: every movable URDF joint on the chain from the base to ee_link must be a device joint (a typo
//     would otherwise freeze that joint at zero);
//   - ee_pose with clutch: a non-RUNNING frame re-arms the latch but HOLDS the last engaged pose (upstream jumps to
//     [0,0,0, 0,0,0,1] on every such frame, so an IK downstream drives the arm toward its base). Before the first
//     engagement, and after a reset, the pose is that same identity seed, as upstream.

#include <array>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "retarget/graph/node.h"
#include "retarget/kinematics/forward_kinematics.h"
#include "retarget/kinematics/model.h"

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

  // ee_pose mode.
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
  static constexpr std::string_view kRobotEePoseInput = "robot_ee_pos";  ///< ee_pose mode with clutch only
  static constexpr std::string_view kEePoseOutput = "ee_pose";
  static constexpr std::string_view kGripperCommandOutput = "gripper_command";
  static constexpr std::string_view kGripperValueSlot = "gripper_value";

  /// @throws std::exception on an invalid configuration, naming the node and the offending joint.
  JointStateRetargeter(std::string name, JointStateRetargeterMode mode, JointStateRetargeterConfig config);

  std::string_view kind() const override { return kKind; }
  JointStateRetargeterMode mode() const { return mode_; }
  /// Joint mode: the emitted joints.
  const std::vector<std::string>& target_joints() const { return targets_; }

  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) override;

  /// Joint mode: target `label` = offset + sign * scale * its device joint, with the current parameters.
  std::optional<DeviceJointAffine> DeviceJointAffineOf(std::string_view label) const override;

  /// ee_pose mode: whether the clutch has latched (is engaged).
  bool clutch_engaged() const { return latched_; }

 private:
  // A target that no device joint feeds but that has an explicit offset is a constant: it emits its offset, as
  // upstream's raw 0 through offset + sign * scale * 0 does.
  static constexpr std::size_t kConstantTarget = static_cast<std::size_t>(-1);
  struct TargetMapping {
    std::size_t device_index;  // slot of the "joints" input feeding this target, or kConstantTarget
    double scale;
    double offset;
    double sign;
  };

  void ConfigureJointMode(JointStateRetargeterConfig& config);
  void ConfigureEePoseMode(const JointStateRetargeterConfig& config);
  void ComputeJoints(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context);
  void ComputeEePose(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context);
  void EmitEePose(NodeOutputs& outputs) const;

  JointStateRetargeterMode mode_;
  std::vector<std::string> device_joints_;

  // Joint mode.
  std::vector<std::string> targets_;
  std::vector<TargetMapping> mappings_;  // per target; scale/offset/sign are kept in sync with the parameters
  std::vector<double> last_targets_;

  // ee_pose mode: the model, its workspace, which device slot feeds which q entry, and the gripper.
  struct FkFeed {
    std::size_t device_index;
    std::size_t q_index;
  };
  std::optional<kin::Model> model_;
  std::optional<kin::Data> data_;
  kin::LinkIndex ee_link_{0};
  std::vector<FkFeed> fk_feeds_;
  Eigen::VectorXd q_;  // (nq x 1)
  std::optional<std::size_t> gripper_index_;
  bool has_robot_ee_input_ = false;
  // Tunable.
  double gripper_open_ = 0.0;
  double gripper_close_ = 0.0;
  bool gripper_normalize_ = false;
  bool clutch_ = false;
  // Per-run state.
  bool latched_ = false;
  Eigen::Vector3d p_origin_ = Eigen::Vector3d::Zero();  // FK position at the latch
  Eigen::Vector3d p_home_ = Eigen::Vector3d::Zero();    // where the latched position maps to
  std::array<double, 7> last_pose_{0, 0, 0, 0, 0, 0, 1};
  double last_gripper_ = 0.0;
};

}  // namespace tb::retarget
