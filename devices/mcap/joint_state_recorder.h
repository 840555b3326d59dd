#pragma once

// Records joint-state frames to MCAP the way Isaac Teleop does (NVIDIA/IsaacTeleop@eb2cbd57:src/core/mcap/ and
// docs/source/references/mcap_record_replay.rst): profile "teleop", one schema core.JointStateOutputRecord
// (encoding "flatbuffer", the .bfbs as data), topics `<source>/joint_state` (every sample) and
// `<source>/joint_state_tracked` (what Isaac Teleop's replay reads), log_time = publish_time = the frame's arrival
// time in ns. Sequence numbers: one u32 counter for both topics, from 0, that every message written advances, so
// each message has its own number (upstream's McapTrackerChannels keeps one counter per tracker's channel set and
// writes `sequence_++` per message: NVIDIA/IsaacTeleop@02e759da:src/core/mcap/cpp/inc/mcap/tracker_channels.hpp).

#include <cstdint>
#include <string>

#include "devices/mcap/joint_state_codec.h"
#include "devices/mcap/mcap_writer.h"
#include "retarget/core/joint_state.h"

namespace tb::mcap {

struct JointStateRecorderOptions {
  std::string source = "leader";  ///< the DeviceIO source name: the topics' prefix
  bool write_all = true;          ///< write `<source>/joint_state`
  bool write_tracked = true;      ///< write `<source>/joint_state_tracked` (one message per engine step)
  McapWriterOptions writer;
};

class JointStateRecorder {
 public:
  /// Creates the file and writes the schema and channels. @throws std::exception naming the file on failure.
  JointStateRecorder(const std::string& path, JointStateRecorderOptions options = {});

  /// Writes one frame (to each enabled topic). @throws std::exception if arrival_time_ns is negative (MCAP times
  /// are unsigned) or on an I/O error.
  void Write(const JointStateFrame& frame);
  /// Finishes the file (summary, footer). Without it the file is still readable up to its last chunk.
  void Close() { writer_.Close(); }

  std::uint64_t frames_written() const { return frames_; }
  McapWriter& writer() { return writer_; }

 private:
  JointStateRecorderOptions options_;
  McapWriter writer_;
  JointStateEncoder encoder_;
  std::uint16_t all_channel_ = 0;
  std::uint16_t tracked_channel_ = 0;
  std::uint64_t frames_ = 0;
  std::uint32_t sequence_ = 0;
};

}  // namespace tb::mcap
