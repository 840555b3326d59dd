#pragma once

// An XR trace: per device (head, each hand, each controller, the pedals) the time-ordered samples of an MCAP
// recording in Isaac Teleop's record layouts (devices/mcap/xr_recorder.h for the topics), and SampleAt() to replay
// them against a clock.

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "devices/xr_samples.h"

namespace tb::devices {

template <typename Sample>
struct XrTimedSample {
  std::int64_t time_ns = 0;  ///< the sample's available time (the MCAP log time)
  Sample sample;
};

/// One device's samples, ordered by time (non-decreasing). Absent samples (sample.present == false: the device
/// was inactive) are kept, so replay sees a device go away as well as come back.
template <typename Sample>
struct XrSeries {
  std::vector<XrTimedSample<Sample>> samples;
  std::string topic;  ///< where they were loaded from; empty when the file has no topic for this device

  bool empty() const { return samples.empty(); }
  std::size_t size() const { return samples.size(); }

  /// The latest sample at or before `t_ns` (of equal times, the last), or nullptr before the first one. A binary
  /// search; no allocation.
  const Sample* SampleAt(std::int64_t t_ns) const {
    const auto after = std::upper_bound(samples.begin(), samples.end(), t_ns,
                                        [](std::int64_t t, const XrTimedSample<Sample>& s) { return t < s.time_ns; });
    return after == samples.begin() ? nullptr : &std::prev(after)->sample;
  }
};

struct XrTrace {
  XrSeries<HeadSample> head;
  XrSeries<HandSample> left_hand;
  XrSeries<HandSample> right_hand;
  XrSeries<ControllerSample> left_controller;
  XrSeries<ControllerSample> right_controller;
  XrSeries<PedalSample> pedals;
  /// Non-empty when the recording was cut short and the part before the cut was kept: where the file ends and
  /// how many samples each device kept. Readers that keep such a trace must say so to their user.
  std::string recovery_note;

  const XrSeries<HandSample>& hand(Side side) const { return side == Side::kLeft ? left_hand : right_hand; }
  const XrSeries<ControllerSample>& controller(Side side) const {
    return side == Side::kLeft ? left_controller : right_controller;
  }
};

struct XrTraceOptions {
  // The DeviceIO source names the topics start with (as XrRecorderOptions).
  std::string head_base = "head";
  std::string hands_base = "hands";
  std::string controllers_base = "controllers";
  std::string pedals_base = "pedals";
  /// A file cut short (no footer, a record cut off) is an error instead of recovered up to its last chunk.
  bool strict = false;
};

/// Loads every XR device found in an MCAP file. Each device is read from `<base>/<channel>_tracked` (as
/// LoadMcapTrace reads `*/joint_state_tracked`), else from `<base>/<channel>`, which is all Isaac Teleop itself
/// writes for head, hands and controllers; a device with neither topic stays empty. A truncated file is recovered
/// up to its last chunk unless options.strict (recovery_note then says where it ends).
/// @throws std::exception naming the file (and the topic) on a read error (with its byte offset), a file with no
/// XR topic, a topic of the wrong schema or encoding, a corrupt message, or times that go backwards.
XrTrace LoadXrTrace(const std::string& path, const XrTraceOptions& options = {});

}  // namespace tb::devices
