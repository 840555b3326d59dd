#pragma once

// The device joint-state frame: what a leader device (devices/) hands to the retargeting graph's
// JointStateSource. It mirrors Isaac Teleop's core.JointStateOutput schema (NVIDIA/IsaacTeleop@eb2cbd57:
// src/core/schema/fbs/joint_state.fbs): joints are keyed by name, so their order on the wire does not matter.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace tb {

/// The most joints one frame may carry (a humanoid with two dexterous hands has about 80): input readers refuse
/// more, so a hostile frame cannot make every per-joint search quadratic.
inline constexpr std::size_t kMaxJointsPerFrame = 1024;

/// One named degree of freedom as read from a device.
struct JointSample {
  std::string name;
  double position = 0.0;  ///< rad for revolute joints, m for prismatic ones
  double velocity = 0.0;  ///< meaningful only when has_velocity
  double effort = 0.0;    ///< meaningful only when has_effort (N·m, A or N, device-defined)
  bool has_velocity = false;
  bool has_effort = false;
  bool valid = true;      ///< false: the device could not read this joint in this frame (stale or missing)
};

/// One timestamped read of a joint-space device.
///
/// A frame is reused from read to read: assigning names and resizing `joints` within their existing capacity
/// does not allocate, which keeps the per-frame path allocation-free after the first frames.
struct JointStateFrame {
  std::string device_id;          ///< static for the lifetime of the stream, e.g. "so101_leader"
  std::vector<JointSample> joints;
  std::int64_t sample_time_ns = 0;   ///< when the device sampled (monotonic clock), ns
  std::int64_t arrival_time_ns = 0;  ///< when the sample reached the host (monotonic clock), ns

  /// The joint named `name`, or nullptr. A duplicated name resolves to its last occurrence (as upstream does).
  const JointSample* Find(std::string_view name) const {
    for (auto it = joints.rbegin(); it != joints.rend(); ++it) {
      if (it->name == name) return &*it;
    }
    return nullptr;
  }
};

/// The six SO-101 joints, in servo-id order (ids 1..6): the names LeRobot's calibration files and Isaac Teleop's
/// SO-101 plugin use, and the order of teleopbench's CSV traces.
inline constexpr std::array<std::string_view, 6> kSo101JointNames = {"shoulder_pan", "shoulder_lift", "elbow_flex",
                                                                      "wrist_flex",   "wrist_roll",    "gripper"};

/// kSo101JointNames as strings.
inline const std::vector<std::string>& So101JointNames() {
  static const std::vector<std::string> names(kSo101JointNames.begin(), kSo101JointNames.end());
  return names;
}

/// A joint trace: timestamped joint-state frames, as recorded (loaders and writers: devices/replay/joint_trace.h).
struct JointTrace {
  std::vector<JointStateFrame> frames;  ///< sample times strictly increase
  /// Non-empty when the recording was cut short (a killed recorder) and the part before the cut was kept: where
  /// the file ends and what was kept. Readers that keep such a trace must say so to their user.
  std::string recovery_note;
};

}  // namespace tb
