#pragma once

// Joint-state frames as FlatBuffers in Isaac Teleop's core.JointStateOutputRecord layout (devices/mcap/
// joint_state.fbs), the MCAP payload of the `<source>/joint_state` and `<source>/joint_state_tracked` topics.

#include <cstdint>
#include <memory>
#include <span>
#include <string_view>

#include "retarget/core/joint_state.h"

namespace tb::mcap {

inline constexpr std::string_view kJointStateSchemaName = "core.JointStateOutputRecord";
inline constexpr std::string_view kFlatbufferEncoding = "flatbuffer";
inline constexpr std::string_view kJointStateTopicSuffix = "/joint_state";
inline constexpr std::string_view kJointStateTrackedTopicSuffix = "/joint_state_tracked";
/// Channel metadata of teleopbench's joint-state topics: the unit of every position, the gripper included (upstream
/// writes no metadata; a reader refuses another unit than radians).
inline constexpr std::string_view kPositionUnitKey = "position_unit";
inline constexpr std::string_view kPositionUnitRadians = "rad";

/// The binary FlatBuffers schema (.bfbs, a reflection.Schema) of joint_state.fbs: the MCAP Schema record's data.
std::span<const std::uint8_t> JointStateBinarySchema();

/// Encodes frames into one reused FlatBufferBuilder: no allocation per frame once the builder has grown.
class JointStateEncoder {
 public:
  JointStateEncoder();
  ~JointStateEncoder();
  JointStateEncoder(const JointStateEncoder&) = delete;
  JointStateEncoder& operator=(const JointStateEncoder&) = delete;

  /// Encodes `frame` (timestamps: available = arrival_time_ns, sample and raw device = sample_time_ns). Joint
  /// positions, velocities and efforts are narrowed to float, as in the schema. has_velocity / has_effort are set
  /// when any joint has them. The span is valid until the next call.
  std::span<const std::uint8_t> Encode(const JointStateFrame& frame);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Verifies and decodes one JointStateOutputRecord into `frame`, reusing its storage. Returns false (and clears
/// the joints) for a record without data (the device was inactive).
/// @throws std::exception if the buffer fails FlatBuffers verification (e.g. a JointState without a name).
bool DecodeJointStateRecord(std::span<const std::uint8_t> data, JointStateFrame& frame);

}  // namespace tb::mcap
