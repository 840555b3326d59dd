#pragma once

// Records XR tracker samples (head, hands, motion controllers, generic 3-axis pedal) to MCAP the way Isaac Teleop
// does (NVIDIA/IsaacTeleop@02e759da:src/core/mcap/cpp/inc/mcap/tracker_channels.hpp and
// NVIDIA/IsaacTeleop@132edfd4:src/core/mcap/cpp/inc/mcap/recording_traits.hpp): profile "teleop", one schema per
// record type (core.HeadPoseRecord, core.HandPoseRecord, core.ControllerSnapshotRecord,
// core.Generic3AxisPedalOutputRecord; encoding "flatbuffer", the .bfbs as data), log_time = publish_time = the
// sample's available time in ns.
//
// Topics are `<base>/<channel>` as upstream's mcap_topic() builds them, with upstream's channel names:
//
//   device       base (default)   channels                                   upstream records / replays
//   head         "head"           head, head_tracked                         head / head
//   hands        "hands"          left_hand(_tracked), right_hand(_tracked)  left_hand, right_hand / same
//   controllers  "controllers"    left_controller(_tracked), right_...       left_controller, ... / same
//   pedals       "pedals"         pedals, pedals_tracked                     pedals, pedals_tracked / pedals_tracked
//
// Upstream gives only the pedals a `_tracked` channel; head, hands and controllers record one message per session
// step on the plain channel, which is also what their replay reads. teleopbench follows the joint-state pattern
// for every device (`<channel>`: every sample; `<channel>_tracked`: one per engine step, what our XrTrace loads),
// so the plain channels stay what upstream's replay expects and the `_tracked` ones are an addition it ignores.
//
// Sequence numbers: one u32 counter per device group (head, hands, controllers, pedals), from 0, as upstream keeps one
// per McapTrackerChannels; every message written advances it (upstream's write() takes `sequence_++`), so the two
// topics of one Write, and the left and right hand or controller, get numbers of their own.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "devices/mcap/mcap_writer.h"
#include "devices/mcap/xr_codec.h"
#include "devices/xr_samples.h"

namespace tb::mcap {

inline constexpr std::string_view kHeadChannel = "head";
inline constexpr std::string_view kLeftHandChannel = "left_hand";
inline constexpr std::string_view kRightHandChannel = "right_hand";
inline constexpr std::string_view kLeftControllerChannel = "left_controller";
inline constexpr std::string_view kRightControllerChannel = "right_controller";
inline constexpr std::string_view kPedalsChannel = "pedals";
inline constexpr std::string_view kTrackedChannelSuffix = "_tracked";

/// `<base>/<channel>` (upstream's mcap_topic()), plus "_tracked" when `tracked`.
std::string XrTopic(std::string_view base, std::string_view channel, bool tracked);

struct XrRecorderOptions {
  // Which devices get a schema and channels. Writing a device that is off throws.
  bool head = true;
  bool hands = true;
  bool controllers = true;
  bool pedals = true;
  // The DeviceIO source names: the topics' prefixes (upstream: each Source's `name`).
  std::string head_base = "head";
  std::string hands_base = "hands";
  std::string controllers_base = "controllers";
  std::string pedals_base = "pedals";
  bool write_all = true;      ///< write `<base>/<channel>` (every sample)
  bool write_tracked = true;  ///< write `<base>/<channel>_tracked` (one message per engine step)
  McapWriterOptions writer;
};

class XrRecorder {
 public:
  /// Creates the file and writes the schemas and channels of the enabled devices.
  /// @throws std::exception naming the file on failure, with no device or no topic enabled, or an empty base.
  XrRecorder(const std::string& path, XrRecorderOptions options = {});

  /// Writes one sample (to each enabled topic of its device; an absent sample is a record with the timestamp
  /// alone). @throws std::exception naming the file and topic if the device is not enabled, if the available time
  /// is negative (MCAP times are unsigned), or on an I/O error.
  void Write(const devices::HeadSample& sample);
  void Write(const devices::HandSample& sample, devices::Side side);
  void Write(const devices::ControllerSample& sample, devices::Side side);
  void Write(const devices::PedalSample& sample);

  /// Finishes the file (summary, footer). Without it the file is still readable up to its last chunk.
  void Close() { writer_.Close(); }

  std::uint64_t samples_written() const { return samples_; }
  McapWriter& writer() { return writer_; }

 private:
  struct Channels {
    std::uint16_t all = 0;
    std::uint16_t tracked = 0;
    std::string topic;  // for messages: the plain topic, even when only the tracked one is written
  };
  Channels AddChannels(std::uint16_t schema, const std::string& base, std::string_view channel);
  void WriteRecord(const Channels& channels, std::uint32_t& sequence, std::int64_t available_ns,
                   std::span<const std::uint8_t> data);

  XrRecorderOptions options_;
  McapWriter writer_;
  XrEncoder encoder_;
  Channels head_, left_hand_, right_hand_, left_controller_, right_controller_, pedals_;
  std::uint32_t head_sequence_ = 0;
  std::uint32_t hands_sequence_ = 0;
  std::uint32_t controllers_sequence_ = 0;
  std::uint32_t pedals_sequence_ = 0;
  std::uint64_t samples_ = 0;
};

}  // namespace tb::mcap
