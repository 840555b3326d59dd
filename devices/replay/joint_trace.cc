#include "devices/replay/joint_trace.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string_view>
#include <utility>

#include "devices/mcap/joint_state_codec.h"
#include "devices/mcap/joint_state_recorder.h"
#include "devices/mcap/mcap_reader.h"
#include "devices/replay/csv_trace.h"
#include "retarget/core/atomic_file.h"
#include "retarget/core/error.h"

namespace tb::devices {
namespace {

bool EndsWith(std::string_view text, std::string_view suffix) {
  return text.size() >= suffix.size() && text.substr(text.size() - suffix.size()) == suffix;
}

const mcap::McapChannel& ChooseChannel(const mcap::McapReader& reader, const std::string& path,
                                       const McapTraceOptions& options) {
  std::vector<std::string> topics;
  for (const auto& channel : reader.channels()) topics.push_back(channel.topic);
  if (!options.topic.empty()) {
    const mcap::McapChannel* channel = reader.FindChannel(options.topic);
    TB_THROW_UNLESS(channel != nullptr, "LoadMcapTrace(): '", path, "' has no topic '", options.topic,
                    "'; topics: ", FormatNameList(topics));
    return *channel;
  }
  // `_tracked` first, as upstream's ReplayJointStateTrackerImpl reads only that topic; `<source>/joint_state` may hold
  // more samples (every one drained from the device, several per step) than the replay would see.
  for (const std::string_view suffix : {mcap::kJointStateTrackedTopicSuffix, mcap::kJointStateTopicSuffix}) {
    const mcap::McapChannel* found = nullptr;
    int count = 0;
    for (const auto& channel : reader.channels()) {
      if (EndsWith(channel.topic, suffix)) {
        found = &channel;
        ++count;
      }
    }
    TB_THROW_UNLESS(count <= 1, "LoadMcapTrace(): '", path, "' has several '*", suffix,
                    "' topics; choose one of ", FormatNameList(topics));
    if (found != nullptr) return *found;
  }
  TB_THROW("LoadMcapTrace(): '", path, "' has no '*/joint_state' topic; topics: ", FormatNameList(topics));
}

}  // namespace

McapJointStates ReadMcapJointStates(const std::string& path, const McapTraceOptions& options) {
  const mcap::McapReader reader = mcap::McapReader::Open(path, {.allow_recovery = !options.strict});
  const mcap::McapChannel& channel = ChooseChannel(reader, path, options);
  const mcap::McapSchema* schema = reader.FindSchema(channel.schema_id);
  TB_THROW_UNLESS(channel.message_encoding == mcap::kFlatbufferEncoding && schema != nullptr &&
                      schema->name == mcap::kJointStateSchemaName,
                  "LoadMcapTrace(): '", path, "' topic '", channel.topic, "' is not ", mcap::kJointStateSchemaName,
                  " in flatbuffer encoding");
  for (const auto& [key, value] : channel.metadata) {
    TB_THROW_UNLESS(key != mcap::kPositionUnitKey || value == mcap::kPositionUnitRadians, "LoadMcapTrace(): '", path,
                    "' topic '", channel.topic, "' says its positions are in '", value, "'; expected '",
                    mcap::kPositionUnitRadians, "' (", mcap::kPositionUnitKey, ")");
  }
  McapJointStates states;
  states.topic = channel.topic;
  JointTrace& trace = states.trace;
  for (const mcap::McapMessage& message : reader.messages()) {
    if (message.channel_id != channel.id) continue;
    JointStateFrame frame;
    try {
      if (!mcap::DecodeJointStateRecord(message.data, frame)) continue;  // device inactive: no sample
    } catch (const tb::Error& e) {  // rethrown with the file and the message's time
      TB_THROW("LoadMcapTrace(): '", path, "' topic '", channel.topic, "' message at log time ", message.log_time,
               ": ", e.what());
    }
    TB_THROW_UNLESS(trace.frames.empty() || frame.sample_time_ns > trace.frames.back().sample_time_ns,
                    "LoadMcapTrace(): '", path, "' topic '", channel.topic, "': sample times do not increase at ",
                    frame.sample_time_ns, " ns");
    trace.frames.push_back(std::move(frame));
    states.log_time_ns.push_back(static_cast<std::int64_t>(message.log_time));
  }
  if (reader.recovered()) {
    trace.recovery_note = internal::Concat("'", path, "' was cut short: ", reader.recovery_note(), "; topic '",
                                           channel.topic, "' keeps ", trace.frames.size(), " frames");
  }
  return states;
}

JointTrace LoadMcapTrace(const std::string& path, const McapTraceOptions& options) {
  McapJointStates states = ReadMcapJointStates(path, options);
  return std::move(states.trace);
}

void SaveMcapTrace(const JointTrace& trace, const std::string& path, const McapTraceWriteOptions& options) {
  PendingFile file(path, "SaveMcapTrace()");  // removed unless committed: an error leaves no partial output
  mcap::JointStateRecorderOptions recorder_options;
  recorder_options.source = options.source;
  recorder_options.writer.compression = options.compression;
  mcap::JointStateRecorder recorder(file.temporary().string(), recorder_options);
  for (const JointStateFrame& frame : trace.frames) recorder.Write(frame);
  recorder.Close();
  file.Commit();
}

JointTrace LoadTrace(const std::string& path) {
  if (EndsWith(path, ".mcap")) return LoadMcapTrace(path);
  return LoadCsvTrace(path);
}

}  // namespace tb::devices
