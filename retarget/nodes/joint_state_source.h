#pragma once

// JointStateSource: turns a device joint-state frame into the configured joints, in order (upstream's
// JointStateSource, documented in NVIDIA/IsaacTeleop@eb2cbd57:docs/source/references/retargeting/joint_space.rst).
//
// Input  "deviceio_joint_state" (optional): one joint-state-frame slot. Absent = the device produced no frame.
// Output "joints" (optional): a named scalar group, one float per configured joint name, in that order.
//
// Deviation from upstream, on purpose: upstream turns a joint that is missing from the frame into 0.0 and ignores
// the `valid` flag, so a dropped servo read commands the follower to zero. Here, if any configured joint is missing
// from the frame, flagged invalid, or not finite, the whole "joints" group is absent for that frame, so every
// downstream retargeter holds its last value; last_status() says why, and the counters count such frames.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "retarget/graph/node.h"

namespace tb::retarget {

struct JointStateSourceConfig {
  /// The device stream to read, e.g. "so101_leader" (upstream's collection id). Informational for the graph.
  std::string collection_id;
  /// The joints to emit, in order. Must be non-empty and unique.
  std::vector<std::string> joint_names;
};

class JointStateSource final : public Node {
 public:
  static constexpr std::string_view kKind = "JointStateSource";
  static constexpr std::string_view kDeviceInput = "deviceio_joint_state";
  static constexpr std::string_view kJointsOutput = "joints";

  /// What the last frame produced.
  enum class Status : std::uint8_t {
    kOk,            ///< every joint present and valid: "joints" emitted
    kNoFrame,       ///< the device input was absent
    kMissingJoint,  ///< a configured joint was not in the frame: "joints" absent
    kInvalidJoint,  ///< a configured joint was flagged invalid or was not finite: "joints" absent
  };

  /// @throws std::exception if joint_names is empty or has duplicates.
  JointStateSource(std::string name, JointStateSourceConfig config);

  std::string_view kind() const override { return kKind; }
  const JointStateSourceConfig& config() const { return config_; }

  Status last_status() const { return last_status_; }
  /// The configured joint that caused the last kMissingJoint or kInvalidJoint.
  const std::string& last_bad_joint() const { return config_.joint_names[last_bad_joint_]; }
  std::int64_t missing_joint_frames() const { return missing_joint_frames_; }
  std::int64_t invalid_joint_frames() const { return invalid_joint_frames_; }

  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) override;

 private:
  JointStateSourceConfig config_;
  std::vector<std::size_t> wire_index_hint_;  // per configured joint: where it was in the previous frame
  Status last_status_ = Status::kNoFrame;
  std::size_t last_bad_joint_ = 0;
  std::int64_t missing_joint_frames_ = 0;
  std::int64_t invalid_joint_frames_ = 0;
};

std::string_view JointStateSourceStatusName(JointStateSource::Status status);

}  // namespace tb::retarget
