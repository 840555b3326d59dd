#pragma once

// A joint trace: a sequence of timestamped joint-state frames, loaded from a recording (MCAP or CSV) and
// replayed by TraceReplay, or converted between the two formats.

#include <cstdint>
#include <string>
#include <vector>

#include "devices/mcap/mcap_format.h"
#include "retarget/core/joint_state.h"

namespace tb::devices {

using tb::JointTrace;

struct McapTraceOptions {
  /// The topic to read. Empty: the only `*/joint_state_tracked` topic of the file (the one Isaac Teleop's replay
  /// reads: one sample per session step), else the only `*/joint_state` one (an error lists them if there are
  /// several).
  std::string topic;
  /// A file cut short (no footer, a record cut off) is an error instead of recovered up to its last chunk.
  bool strict = false;
};

/// One joint-state topic of an MCAP file as read: the trace, and what a trace leaves out.
struct McapJointStates {
  std::string topic;                      ///< the topic read (chosen as McapTraceOptions::topic says)
  JointTrace trace;
  std::vector<std::int64_t> log_time_ns;  ///< each frame's MCAP log time (the writer's clock), one per frame
};

/// Reads the joint states of one topic of an MCAP file, recovering a truncated file up to its last chunk unless
/// options.strict (JointTrace::recovery_note then says where it ends and how many frames were kept). Messages of an
/// inactive device (a record without data) are skipped, as the replay skips them.
/// @throws std::exception naming the file on a read error, a missing or ambiguous topic, or a bad message.
McapJointStates ReadMcapJointStates(const std::string& path, const McapTraceOptions& options = {});

/// ReadMcapJointStates' trace.
JointTrace LoadMcapTrace(const std::string& path, const McapTraceOptions& options = {});

struct McapTraceWriteOptions {
  std::string source = "leader";  ///< topics `<source>/joint_state` and `<source>/joint_state_tracked`
  mcap::Compression compression = mcap::Compression::kNone;
};

/// Writes `trace` to `path` atomically: a temporary file next to it, renamed into place only on success.
/// log_time = each frame's arrival_time_ns. @throws std::exception naming the file on failure.
void SaveMcapTrace(const JointTrace& trace, const std::string& path, const McapTraceWriteOptions& options = {});

/// Loads a trace from `path`, choosing the format by extension (.mcap, else CSV with default options).
JointTrace LoadTrace(const std::string& path);

}  // namespace tb::devices
