#include "devices/mcap/joint_state_recorder.h"

#include <string>
#include <utility>
#include <vector>

#include "retarget/core/error.h"

namespace tb::mcap {

JointStateRecorder::JointStateRecorder(const std::string& path, JointStateRecorderOptions options)
    : options_(std::move(options)), writer_(path, options_.writer) {
  TB_THROW_UNLESS(options_.write_all || options_.write_tracked, "JointStateRecorder(): '", path,
                  "': neither topic is enabled");
  TB_THROW_UNLESS(!options_.source.empty(), "JointStateRecorder(): '", path, "': empty source name");
  const std::uint16_t schema = writer_.AddSchema(kJointStateSchemaName, kFlatbufferEncoding, JointStateBinarySchema());
  const std::vector<std::pair<std::string, std::string>> metadata = {
      {std::string(kPositionUnitKey), std::string(kPositionUnitRadians)}};
  if (options_.write_all) {
    all_channel_ = writer_.AddChannel(schema, options_.source + std::string(kJointStateTopicSuffix),
                                      kFlatbufferEncoding, metadata);
  }
  if (options_.write_tracked) {
    tracked_channel_ = writer_.AddChannel(schema, options_.source + std::string(kJointStateTrackedTopicSuffix),
                                          kFlatbufferEncoding, metadata);
  }
}

void JointStateRecorder::Write(const JointStateFrame& frame) {
  TB_THROW_UNLESS(frame.arrival_time_ns >= 0, "JointStateRecorder::Write(): '", writer_.path(),
                  "': negative arrival time ", frame.arrival_time_ns, " ns (MCAP log times are unsigned)");
  const std::span<const std::uint8_t> data = encoder_.Encode(frame);
  const auto log_time = static_cast<std::uint64_t>(frame.arrival_time_ns);
  // Every message takes the next number, on either topic (upstream's McapTrackerChannels::write: sequence_++).
  if (all_channel_ != 0) writer_.WriteMessage(all_channel_, sequence_++, log_time, log_time, data);
  if (tracked_channel_ != 0) writer_.WriteMessage(tracked_channel_, sequence_++, log_time, log_time, data);
  ++frames_;
}

}  // namespace tb::mcap
