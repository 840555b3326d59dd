#include "devices/replay/xr_trace.h"

#include <string_view>
#include <vector>

#include "devices/mcap/joint_state_codec.h"  // kFlatbufferEncoding
#include "devices/mcap/mcap_reader.h"
#include "devices/mcap/xr_codec.h"
#include "devices/mcap/xr_recorder.h"
#include "retarget/core/error.h"

namespace tb::devices {
namespace {

// The `_tracked` topic of a device, else its plain one, else nullptr.
const mcap::McapChannel* FindDeviceChannel(const mcap::McapReader& reader, std::string_view base,
                                           std::string_view channel) {
  if (const mcap::McapChannel* tracked = reader.FindChannel(mcap::XrTopic(base, channel, true))) return tracked;
  return reader.FindChannel(mcap::XrTopic(base, channel, false));
}

template <typename Sample, typename Decode>
void LoadStream(const mcap::McapReader& reader, const std::string& path, std::string_view base,
                std::string_view channel_name, std::string_view schema_name, Decode decode, XrSeries<Sample>& stream) {
  const mcap::McapChannel* channel = FindDeviceChannel(reader, base, channel_name);
  if (channel == nullptr) return;
  const mcap::McapSchema* schema = reader.FindSchema(channel->schema_id);
  TB_THROW_UNLESS(channel->message_encoding == mcap::kFlatbufferEncoding && schema != nullptr &&
                      schema->name == schema_name && schema->encoding == mcap::kFlatbufferEncoding,
                  "LoadXrTrace(): '", path, "' topic '", channel->topic, "' is not ", schema_name,
                  " in flatbuffer encoding (schema '", schema != nullptr ? schema->name : std::string("<none>"),
                  "', message encoding '", channel->message_encoding, "')");
  stream.topic = channel->topic;
  for (const mcap::McapMessage& message : reader.messages()) {
    if (message.channel_id != channel->id) continue;
    XrTimedSample<Sample> timed;
    try {
      decode(message.data, timed.sample);
    } catch (const tb::Error& e) {  // rethrown with the file, the topic and the message's place
      TB_THROW("LoadXrTrace(): '", path, "' topic '", channel->topic, "' message ", message.sequence,
               " at log time ", message.log_time, ": ", e.what());
    }
    timed.time_ns = timed.sample.timestamp.available_ns;
    TB_THROW_UNLESS(stream.samples.empty() || timed.time_ns >= stream.samples.back().time_ns, "LoadXrTrace(): '",
                    path, "' topic '", channel->topic, "': available times go backwards at ", timed.time_ns,
                    " ns (previous ", stream.samples.back().time_ns, " ns)");
    stream.samples.push_back(timed);
  }
}

}  // namespace

XrTrace LoadXrTrace(const std::string& path, const XrTraceOptions& options) {
  const mcap::McapReader reader = mcap::McapReader::Open(path, {.allow_recovery = !options.strict});
  XrTrace trace;
  LoadStream(reader, path, options.head_base, mcap::kHeadChannel, mcap::kHeadSchemaName, mcap::DecodeHeadRecord,
             trace.head);
  LoadStream(reader, path, options.hands_base, mcap::kLeftHandChannel, mcap::kHandSchemaName,
             mcap::DecodeHandRecord, trace.left_hand);
  LoadStream(reader, path, options.hands_base, mcap::kRightHandChannel, mcap::kHandSchemaName,
             mcap::DecodeHandRecord, trace.right_hand);
  LoadStream(reader, path, options.controllers_base, mcap::kLeftControllerChannel, mcap::kControllerSchemaName,
             mcap::DecodeControllerRecord, trace.left_controller);
  LoadStream(reader, path, options.controllers_base, mcap::kRightControllerChannel, mcap::kControllerSchemaName,
             mcap::DecodeControllerRecord, trace.right_controller);
  LoadStream(reader, path, options.pedals_base, mcap::kPedalsChannel, mcap::kPedalSchemaName,
             mcap::DecodePedalRecord, trace.pedals);
  const bool any = !trace.head.topic.empty() || !trace.left_hand.topic.empty() || !trace.right_hand.topic.empty() ||
                   !trace.left_controller.topic.empty() || !trace.right_controller.topic.empty() ||
                   !trace.pedals.topic.empty();
  if (!any) {
    std::vector<std::string> topics;
    for (const auto& channel : reader.channels()) topics.push_back(channel.topic);
    TB_THROW("LoadXrTrace(): '", path, "' has no XR topic (", mcap::XrTopic(options.head_base, mcap::kHeadChannel, true),
             ", ", mcap::XrTopic(options.hands_base, "{left,right}_hand", true), ", ",
             mcap::XrTopic(options.controllers_base, "{left,right}_controller", true), ", ",
             mcap::XrTopic(options.pedals_base, mcap::kPedalsChannel, true),
             " or the same without _tracked); topics: ", FormatNameList(topics));
  }
  if (reader.recovered()) {
    trace.recovery_note = internal::Concat(
        "'", path, "' was cut short: ", reader.recovery_note(), "; kept ", trace.head.size(), " head, ",
        trace.left_hand.size(), " left hand, ", trace.right_hand.size(), " right hand, ", trace.left_controller.size(),
        " left controller, ", trace.right_controller.size(), " right controller and ", trace.pedals.size(),
        " pedal samples");
  }
  return trace;
}

}  // namespace tb::devices
