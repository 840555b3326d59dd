#pragma once

// JointLeadCompensator: cancels a known latency between a leader and its follower by predicting each joint `lead_s`
// ahead along a low-pass filtered velocity. teleopbench's own node (Isaac Teleop has none like it); its lead is the
// parameter `teleopbench tune` is shown to recover against an injected device latency.
//
//   out_j = q_j + lead_s · v̂_j
//   at each new input value (any joint changed):  v̂_j ← v̂_j + β (Δq_j / Δt − v̂_j),  β = 1 − exp(−2π f_c Δt)
//
// Δt is the graph's sim time since the input last changed, so a leader sampled slower than the graph computes (a
// 30 Hz arm in a 100 Hz loop) gives one velocity step per sample, not a spike and two zeros. An input that has not
// changed for `max_hold_s` is taken as still: v̂ = 0, so a stopped arm is not extrapolated for ever. The first frame
// of an episode (and the first after a reset) passes through with v̂ = 0.
//
// Input "joint_targets" and output "joint_targets": the named scalars of `joint_names` (it drops in behind
// JointStateRetargeter's joint mode). Parameters (live): "lead_s" in [0, 1] s, "velocity_cutoff_hz" in (0, 1000].
// Allocation-free per frame.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "retarget/graph/node.h"

namespace tb::retarget {

struct JointLeadCompensatorConfig {
  double lead_s = 0.0;               ///< how far ahead to predict (s)
  double velocity_cutoff_hz = 5.0;   ///< the velocity filter's cut-off (Hz)
  double max_hold_s = 0.1;           ///< an input unchanged this long is a still arm (s)
};

class JointLeadCompensator final : public Node {
 public:
  static constexpr std::string_view kKind = "JointLeadCompensator";
  static constexpr std::string_view kJointTargetsInput = "joint_targets";
  static constexpr std::string_view kJointTargetsOutput = "joint_targets";

  /// @throws std::exception naming the node if joint_names is empty or repeats a joint, or a setting is out of range.
  JointLeadCompensator(std::string name, std::vector<std::string> joint_names, JointLeadCompensatorConfig config = {});

  std::string_view kind() const override { return kKind; }
  const std::vector<std::string>& joint_names() const { return joint_names_; }
  const JointLeadCompensatorConfig& config() const { return config_; }

  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) override;

 private:
  std::vector<std::string> joint_names_;
  JointLeadCompensatorConfig config_;
  bool latched_ = false;             // an input has been seen this episode
  std::int64_t last_change_ns_ = 0;  // sim time of the last new input value
  std::vector<double> last_input_;   // per joint
  std::vector<double> velocity_;     // per joint: v̂
};

}  // namespace tb::retarget
