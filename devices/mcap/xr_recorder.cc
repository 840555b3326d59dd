#include "devices/mcap/xr_recorder.h"

#include <utility>

#include "devices/mcap/joint_state_codec.h"  // kFlatbufferEncoding
#include "retarget/core/error.h"

namespace tb::mcap {

std::string XrTopic(std::string_view base, std::string_view channel, bool tracked) {
  std::string topic;
  topic.reserve(base.size() + 1 + channel.size() + kTrackedChannelSuffix.size());
  topic.append(base).append("/").append(channel);
  if (tracked) topic.append(kTrackedChannelSuffix);
  return topic;
}

XrRecorder::XrRecorder(const std::string& path, XrRecorderOptions options)
    : options_(std::move(options)), writer_(path, options_.writer) {
  TB_THROW_UNLESS(options_.write_all || options_.write_tracked, "XrRecorder(): '", path,
                  "': neither the plain nor the _tracked topics are enabled");
  TB_THROW_UNLESS(options_.head || options_.hands || options_.controllers || options_.pedals, "XrRecorder(): '",
                  path, "': no device is enabled");
  if (options_.head) {
    const std::uint16_t schema = writer_.AddSchema(kHeadSchemaName, kFlatbufferEncoding, HeadBinarySchema());
    head_ = AddChannels(schema, options_.head_base, kHeadChannel);
  }
  if (options_.hands) {
    const std::uint16_t schema = writer_.AddSchema(kHandSchemaName, kFlatbufferEncoding, HandBinarySchema());
    left_hand_ = AddChannels(schema, options_.hands_base, kLeftHandChannel);
    right_hand_ = AddChannels(schema, options_.hands_base, kRightHandChannel);
  }
  if (options_.controllers) {
    const std::uint16_t schema =
        writer_.AddSchema(kControllerSchemaName, kFlatbufferEncoding, ControllerBinarySchema());
    left_controller_ = AddChannels(schema, options_.controllers_base, kLeftControllerChannel);
    right_controller_ = AddChannels(schema, options_.controllers_base, kRightControllerChannel);
  }
  if (options_.pedals) {
    const std::uint16_t schema = writer_.AddSchema(kPedalSchemaName, kFlatbufferEncoding, PedalBinarySchema());
    pedals_ = AddChannels(schema, options_.pedals_base, kPedalsChannel);
  }
}

XrRecorder::Channels XrRecorder::AddChannels(std::uint16_t schema, const std::string& base,
                                             std::string_view channel) {
  TB_THROW_UNLESS(!base.empty(), "XrRecorder(): '", writer_.path(), "': empty base name for the '", channel,
                  "' channel");
  Channels channels;
  channels.topic = XrTopic(base, channel, false);
  if (options_.write_all) channels.all = writer_.AddChannel(schema, channels.topic, kFlatbufferEncoding);
  if (options_.write_tracked) {
    channels.tracked = writer_.AddChannel(schema, XrTopic(base, channel, true), kFlatbufferEncoding);
  }
  return channels;
}

void XrRecorder::WriteRecord(const Channels& channels, std::uint32_t& sequence, std::int64_t available_ns,
                             std::span<const std::uint8_t> data) {
  TB_THROW_UNLESS(available_ns >= 0, "XrRecorder::Write(): '", writer_.path(), "' topic '", channels.topic,
                  "': negative available time ", available_ns, " ns (MCAP log times are unsigned)");
  const auto log_time = static_cast<std::uint64_t>(available_ns);
  // Every message takes the next number of its device group, on either topic (upstream: sequence_++ per write).
  if (channels.all != 0) writer_.WriteMessage(channels.all, sequence++, log_time, log_time, data);
  if (channels.tracked != 0) writer_.WriteMessage(channels.tracked, sequence++, log_time, log_time, data);
  ++samples_;
}

void XrRecorder::Write(const devices::HeadSample& sample) {
  TB_THROW_UNLESS(options_.head, "XrRecorder::Write(): '", writer_.path(),
                  "': a head sample, but the head device is not enabled");
  WriteRecord(head_, head_sequence_, sample.timestamp.available_ns, encoder_.Encode(sample));
}

void XrRecorder::Write(const devices::HandSample& sample, devices::Side side) {
  TB_THROW_UNLESS(options_.hands, "XrRecorder::Write(): '", writer_.path(), "': a ", devices::SideName(side),
                  " hand sample, but the hands device is not enabled");
  WriteRecord(side == devices::Side::kLeft ? left_hand_ : right_hand_, hands_sequence_,
              sample.timestamp.available_ns, encoder_.Encode(sample));
}

void XrRecorder::Write(const devices::ControllerSample& sample, devices::Side side) {
  TB_THROW_UNLESS(options_.controllers, "XrRecorder::Write(): '", writer_.path(), "': a ",
                  devices::SideName(side), " controller sample, but the controllers device is not enabled");
  WriteRecord(side == devices::Side::kLeft ? left_controller_ : right_controller_, controllers_sequence_,
              sample.timestamp.available_ns, encoder_.Encode(sample));
}

void XrRecorder::Write(const devices::PedalSample& sample) {
  TB_THROW_UNLESS(options_.pedals, "XrRecorder::Write(): '", writer_.path(),
                  "': a pedal sample, but the pedals device is not enabled");
  WriteRecord(pedals_, pedals_sequence_, sample.timestamp.available_ns, encoder_.Encode(sample));
}

}  // namespace tb::mcap
