// XR tracker samples (head, hands, controllers, pedals) in MCAP in Isaac Teleop's record layouts: the codecs, the
// recorder's schemas / channels / times, loading an XrTrace (strict and recovered), and SampleAt.

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <random>
#include <span>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "devices/mcap/joint_state_codec.h"
#include "devices/mcap/mcap_reader.h"
#include "devices/mcap/mcap_writer.h"
#include "devices/mcap/xr_codec.h"
#include "devices/mcap/xr_recorder.h"
#include "devices/replay/xr_trace.h"
#include "devices/xr_samples.h"
#include "retarget/core/error.h"
#include "tests/devices_mcap/mcap_test_util.h"
#include "tests/support/counting_allocator.h"

namespace tb::devices {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::Pair;
using ::testing::ThrowsMessage;
using tb::testing::ReadBytes;
using tb::testing::ScratchPath;
using tb::testing::WriteBytes;

// Samples hold float32 and travel as float32, so a round trip is bit-exact: the tests compare with operator==
// (tolerance zero) rather than a numeric tolerance.
constexpr std::uint32_t kSeed = 20240611;
constexpr std::int64_t kStepNs = 11'111'111;  // 90 Hz
constexpr std::int64_t kStartNs = 1'000'000'000;

class SampleMaker {
 public:
  explicit SampleMaker(std::uint32_t seed) : rng_(seed) {}

  XrTimestamp Timestamp(std::int64_t available_ns) {
    return {available_ns, available_ns - Int(100, 5000), Int(1, 1'000'000'000)};
  }
  XrPose Pose() {
    XrPose pose;
    for (float& p : pose.position) p = Real(-2.f, 2.f);
    for (float& q : pose.orientation_xyzw) q = Real(-1.f, 1.f);
    pose.valid = Bool();
    return pose;
  }
  HeadSample Head(std::int64_t t) {
    HeadSample s;
    s.present = true;
    s.timestamp = Timestamp(t);
    s.pose = Pose();
    s.is_tracked = Bool();
    return s;
  }
  HandSample Hand(std::int64_t t) {
    HandSample s;
    s.present = true;
    s.timestamp = Timestamp(t);
    for (HandJointSample& joint : s.joints) {
      joint.pose = Pose();
      joint.radius = Real(0.004f, 0.02f);
    }
    return s;
  }
  ControllerSample Controller(std::int64_t t) {
    ControllerSample s;
    s.present = true;
    s.timestamp = Timestamp(t);
    s.grip = Pose();
    s.aim = Pose();
    s.trigger = Real(0.f, 1.f);
    s.squeeze = Real(0.f, 1.f);
    s.thumbstick_x = Real(-1.f, 1.f);
    s.thumbstick_y = Real(-1.f, 1.f);
    s.primary_click = Bool();
    s.secondary_click = Bool();
    s.thumbstick_click = Bool();
    s.menu_click = Bool();
    return s;
  }
  PedalSample Pedal(std::int64_t t) {
    PedalSample s;
    s.present = true;
    s.timestamp = Timestamp(t);
    s.left_pedal = Real(-1.f, 1.f);
    s.right_pedal = Real(-1.f, 1.f);
    s.rudder = Real(-1.f, 1.f);
    return s;
  }
  // An absent sample: only the timestamp survives (the record has no data).
  template <typename Sample>
  Sample Absent(std::int64_t t) {
    Sample s;
    s.timestamp = Timestamp(t);
    return s;
  }

 private:
  float Real(float lo, float hi) { return std::uniform_real_distribution<float>(lo, hi)(rng_); }
  std::int64_t Int(std::int64_t lo, std::int64_t hi) { return std::uniform_int_distribution<std::int64_t>(lo, hi)(rng_); }
  bool Bool() { return std::bernoulli_distribution(0.5)(rng_); }

  std::mt19937 rng_;
};

// A recording of every device: kFrames steps, each device absent on some of them.
struct Recorded {
  std::vector<HeadSample> head;
  std::vector<HandSample> left_hand, right_hand;
  std::vector<ControllerSample> left_controller, right_controller;
  std::vector<PedalSample> pedals;
};

Recorded WriteEveryDevice(const std::string& path, int frames, mcap::XrRecorderOptions options = {}) {
  SampleMaker make(kSeed);
  Recorded out;
  mcap::XrRecorder recorder(path, options);
  for (int f = 0; f < frames; ++f) {
    const std::int64_t t = kStartNs + f * kStepNs;
    out.head.push_back(f % 17 == 5 ? make.Absent<HeadSample>(t) : make.Head(t));
    out.left_hand.push_back(f % 7 == 3 ? make.Absent<HandSample>(t) : make.Hand(t));
    out.right_hand.push_back(f % 11 == 0 ? make.Absent<HandSample>(t + 1) : make.Hand(t + 1));
    out.left_controller.push_back(f % 5 == 2 ? make.Absent<ControllerSample>(t + 2) : make.Controller(t + 2));
    out.right_controller.push_back(make.Controller(t + 3));
    out.pedals.push_back(f % 13 == 1 ? make.Absent<PedalSample>(t + 4) : make.Pedal(t + 4));
    recorder.Write(out.head.back());
    recorder.Write(out.left_hand.back(), Side::kLeft);
    recorder.Write(out.right_hand.back(), Side::kRight);
    recorder.Write(out.left_controller.back(), Side::kLeft);
    recorder.Write(out.right_controller.back(), Side::kRight);
    recorder.Write(out.pedals.back());
  }
  recorder.Close();
  return out;
}

template <typename Sample>
std::vector<Sample> SamplesOf(const XrSeries<Sample>& stream) {
  std::vector<Sample> out;
  for (const auto& timed : stream.samples) {
    EXPECT_EQ(timed.time_ns, timed.sample.timestamp.available_ns);
    out.push_back(timed.sample);
  }
  return out;
}

template <typename Sample>
bool IsPrefix(const std::vector<Sample>& prefix, const std::vector<Sample>& all) {
  return prefix.size() <= all.size() && std::equal(prefix.begin(), prefix.end(), all.begin());
}

TEST(XrCodecTest, EveryDeviceRoundTripsEveryField) {
  SampleMaker make(kSeed);
  mcap::XrEncoder encoder;
  for (int i = 0; i < 50; ++i) {
    const std::int64_t t = kStartNs + i * kStepNs;
    const HeadSample head = make.Head(t);
    HeadSample head_out;
    mcap::DecodeHeadRecord(encoder.Encode(head), head_out);
    EXPECT_EQ(head_out, head);

    const HandSample hand = make.Hand(t);
    HandSample hand_out;
    mcap::DecodeHandRecord(encoder.Encode(hand), hand_out);
    EXPECT_EQ(hand_out, hand);

    const ControllerSample controller = make.Controller(t);
    ControllerSample controller_out;
    mcap::DecodeControllerRecord(encoder.Encode(controller), controller_out);
    EXPECT_EQ(controller_out, controller);

    const PedalSample pedal = make.Pedal(t);
    PedalSample pedal_out;
    mcap::DecodePedalRecord(encoder.Encode(pedal), pedal_out);
    EXPECT_EQ(pedal_out, pedal);
  }
}

TEST(XrCodecTest, InvalidPosesAndEveryFlagSurvive) {
  SampleMaker make(kSeed);
  mcap::XrEncoder encoder;
  HandSample hand = make.Hand(kStartNs);
  for (std::size_t i = 0; i < kHandJointCount; ++i) hand.joints[i].pose.valid = i % 2 == 0;
  hand[HandJoint::kLittleTip].radius = 0.0123f;
  HandSample hand_out;
  mcap::DecodeHandRecord(encoder.Encode(hand), hand_out);
  EXPECT_EQ(hand_out, hand);
  EXPECT_FALSE(hand_out[HandJoint::kWrist].pose.valid);  // joint 1
  EXPECT_TRUE(hand_out[HandJoint::kPalm].pose.valid);    // joint 0
  EXPECT_EQ(hand_out[HandJoint::kLittleTip].radius, 0.0123f);

  ControllerSample controller = make.Controller(kStartNs);
  controller.grip.valid = false;
  controller.aim.valid = true;
  controller.primary_click = controller.secondary_click = controller.thumbstick_click = controller.menu_click = true;
  ControllerSample controller_out;
  mcap::DecodeControllerRecord(encoder.Encode(controller), controller_out);
  EXPECT_EQ(controller_out, controller);
  controller.primary_click = controller.secondary_click = controller.thumbstick_click = controller.menu_click = false;
  mcap::DecodeControllerRecord(encoder.Encode(controller), controller_out);
  EXPECT_EQ(controller_out, controller);

  HeadSample head = make.Head(kStartNs);
  head.pose.valid = false;
  head.is_tracked = true;
  HeadSample head_out;
  mcap::DecodeHeadRecord(encoder.Encode(head), head_out);
  EXPECT_EQ(head_out, head);
}

TEST(XrCodecTest, AbsentSamplesKeepOnlyTheirTimestamp) {
  SampleMaker make(kSeed);
  mcap::XrEncoder encoder;
  // Decoding into a sample that held data must clear it.
  HeadSample head = make.Head(5);
  mcap::DecodeHeadRecord(encoder.Encode(make.Absent<HeadSample>(kStartNs)), head);
  EXPECT_FALSE(head.present);
  EXPECT_EQ(head.timestamp.available_ns, kStartNs);
  EXPECT_EQ(head, HeadSample{.timestamp = head.timestamp});

  HandSample hand = make.Hand(5);
  const HandSample absent_hand = make.Absent<HandSample>(kStartNs);
  mcap::DecodeHandRecord(encoder.Encode(absent_hand), hand);
  EXPECT_EQ(hand, absent_hand);

  ControllerSample controller = make.Controller(5);
  const ControllerSample absent_controller = make.Absent<ControllerSample>(kStartNs);
  mcap::DecodeControllerRecord(encoder.Encode(absent_controller), controller);
  EXPECT_EQ(controller, absent_controller);

  PedalSample pedal = make.Pedal(5);
  const PedalSample absent_pedal = make.Absent<PedalSample>(kStartNs);
  mcap::DecodePedalRecord(encoder.Encode(absent_pedal), pedal);
  EXPECT_EQ(pedal, absent_pedal);
}

// xr_record_fuzz's seeds (tests/fuzz/seeds/xr_record_fuzz/): one small record of each type, and an inactive one of
// two, written by this encoder. Each must decode to its sample, so that the fuzzer starts inside every decoder, and
// fit the target's -max_len (scripts/fuzz.sh). After a schema change, write them again with
//   TB_WRITE_XR_FUZZ_SEEDS=1 <build>/tests/devices_mcap/xr_mcap_tests --gtest_filter='*FuzzSeeds*'
constexpr std::size_t kFuzzMaxLen = 2048;

template <typename Sample, typename Decode>
void ExpectSeed(const std::string& name, const Sample& sample, Decode decode) {
  const std::string path = std::string(TB_SOURCE_DIR) + "/tests/fuzz/seeds/xr_record_fuzz/" + name;
  if (std::getenv("TB_WRITE_XR_FUZZ_SEEDS") != nullptr) {
    mcap::XrEncoder encoder;
    const std::span<const std::uint8_t> record = encoder.Encode(sample);
    WriteBytes(path, {record.begin(), record.end()});
  }
  const std::vector<std::uint8_t> bytes = ReadBytes(path);
  ASSERT_FALSE(bytes.empty()) << path << " is missing or empty";
  EXPECT_LE(bytes.size(), kFuzzMaxLen) << path;
  Sample decoded;
  decode(bytes, decoded);
  EXPECT_EQ(decoded, sample) << path;
}

TEST(XrCodecTest, TheFuzzSeedsAreRecordsOfEveryType) {
  const XrTimestamp stamp = {1'000'000'000, 999'990'000, 42};
  HeadSample head{.present = true, .timestamp = stamp, .pose = {{0.f, 1.6f, 0.f}, {0.f, 0.f, 0.f, 1.f}, true},
                  .is_tracked = true};
  ExpectSeed("head.bin", head, mcap::DecodeHeadRecord);
  ExpectSeed("head_inactive.bin", HeadSample{.timestamp = stamp}, mcap::DecodeHeadRecord);

  HandSample hand{.present = true, .timestamp = stamp};
  for (std::size_t j = 0; j < kHandJointCount; ++j) {
    hand.joints[j].pose = {{0.01f * static_cast<float>(j), 0.02f, 0.3f}, {0.f, 0.f, 0.f, 1.f}, j % 2 == 0};
    hand.joints[j].radius = 0.008f;
  }
  ExpectSeed("hand_right.bin", hand, mcap::DecodeHandRecord);

  const XrPose grip = {{0.1f, -0.2f, 0.3f}, {0.f, 0.0871557f, 0.f, 0.9961947f}, true};
  const ControllerSample controller{.present = true, .timestamp = stamp, .grip = grip, .aim = grip, .trigger = 0.5f,
                                    .squeeze = 1.f, .thumbstick_x = -0.25f, .thumbstick_y = 0.75f,
                                    .primary_click = true, .menu_click = true};
  ExpectSeed("controller_right.bin", controller, mcap::DecodeControllerRecord);
  ExpectSeed("controller_inactive.bin", ControllerSample{.timestamp = stamp}, mcap::DecodeControllerRecord);

  const PedalSample pedal{.present = true, .timestamp = stamp, .left_pedal = 0.25f, .right_pedal = 0.5f,
                          .rudder = -0.75f};
  ExpectSeed("pedals.bin", pedal, mcap::DecodePedalRecord);
}

TEST(XrCodecTest, CorruptMessagesAreClearErrors) {
  const std::vector<std::uint8_t> garbage = {1, 2, 3, 4, 5, 6, 7};
  HeadSample head;
  HandSample hand;
  ControllerSample controller;
  PedalSample pedal;
  EXPECT_THAT([&] { mcap::DecodeHeadRecord(garbage, head); },
              ThrowsMessage<tb::Error>(HasSubstr("DecodeHeadRecord(): a 7-byte message is not a valid core.HeadPoseRecord")));
  EXPECT_THAT([&] { mcap::DecodeHandRecord(garbage, hand); },
              ThrowsMessage<tb::Error>(HasSubstr("is not a valid core.HandPoseRecord")));
  EXPECT_THAT([&] { mcap::DecodeControllerRecord(garbage, controller); },
              ThrowsMessage<tb::Error>(HasSubstr("is not a valid core.ControllerSnapshotRecord")));
  EXPECT_THAT([&] { mcap::DecodePedalRecord(garbage, pedal); },
              ThrowsMessage<tb::Error>(HasSubstr("is not a valid core.Generic3AxisPedalOutputRecord")));

  // A hand record cut short: its 26-joint struct runs past the end of the buffer.
  mcap::XrEncoder encoder;
  SampleMaker make(kSeed);
  const auto full = encoder.Encode(make.Hand(kStartNs));
  const std::vector<std::uint8_t> cut(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(full.size() / 2));
  EXPECT_THAT([&] { mcap::DecodeHandRecord(cut, hand); },
              ThrowsMessage<tb::Error>(HasSubstr("-byte message is not a valid core.HandPoseRecord")));
}

TEST(XrCodecTest, MisalignedPayloadsDecode) {
  SampleMaker make(kSeed);
  mcap::XrEncoder encoder;
  const ControllerSample in = make.Controller(kStartNs);
  const auto data = encoder.Encode(in);
  std::vector<std::uint8_t> shifted(data.size() + 1);
  std::copy(data.begin(), data.end(), shifted.begin() + 1);
  ControllerSample out;
  mcap::DecodeControllerRecord(std::span<const std::uint8_t>(shifted).subspan(1), out);
  EXPECT_EQ(out, in);
}

TEST(XrCodecTest, BinarySchemasAreBfbsOfTheirRecords) {
  for (const auto& bfbs : {mcap::HeadBinarySchema(), mcap::HandBinarySchema(), mcap::ControllerBinarySchema(),
                           mcap::PedalBinarySchema()}) {
    ASSERT_GT(bfbs.size(), 8u);
    EXPECT_EQ(std::string(reinterpret_cast<const char*>(bfbs.data()) + 4, 4), "BFBS");
  }
  // Each bfbs names its own root table (reflection.Schema stores object names as strings).
  const auto contains = [](std::span<const std::uint8_t> bfbs, const std::string& text) {
    return std::search(bfbs.begin(), bfbs.end(), text.begin(), text.end()) != bfbs.end();
  };
  EXPECT_TRUE(contains(mcap::HeadBinarySchema(), "core.HeadPoseRecord"));
  EXPECT_TRUE(contains(mcap::HandBinarySchema(), "core.HandJointPose"));
  EXPECT_TRUE(contains(mcap::ControllerBinarySchema(), "core.ControllerInputState"));
  EXPECT_TRUE(contains(mcap::PedalBinarySchema(), "core.Generic3AxisPedalOutputRecord"));
  EXPECT_FALSE(contains(mcap::PedalBinarySchema(), "core.HandPose"));
}

TEST(XrRecorderTest, SchemasChannelsAndTimesAreIsaacTeleops) {
  const std::string path = ScratchPath("xr.mcap");
  constexpr int kFrames = 40;
  const Recorded recorded = WriteEveryDevice(path, kFrames);
  const mcap::McapReader reader = mcap::McapReader::Open(path, {.allow_recovery = false});
  EXPECT_EQ(reader.profile(), "teleop");
  std::vector<std::string> schemas;
  for (const mcap::McapSchema& schema : reader.schemas()) {
    schemas.push_back(schema.name);
    EXPECT_EQ(schema.encoding, "flatbuffer");
  }
  EXPECT_THAT(schemas, ElementsAre("core.HeadPoseRecord", "core.HandPoseRecord", "core.ControllerSnapshotRecord",
                                   "core.Generic3AxisPedalOutputRecord"));
  const auto bfbs_of = [&](std::uint16_t id) {
    const mcap::McapSchema* schema = reader.FindSchema(id);
    return std::vector<std::uint8_t>(schema->data.begin(), schema->data.end());
  };
  const auto as_vector = [](std::span<const std::uint8_t> s) { return std::vector<std::uint8_t>(s.begin(), s.end()); };
  EXPECT_EQ(bfbs_of(1), as_vector(mcap::HeadBinarySchema()));
  EXPECT_EQ(bfbs_of(4), as_vector(mcap::PedalBinarySchema()));

  std::vector<std::string> topics;
  for (const mcap::McapChannel& channel : reader.channels()) {
    topics.push_back(channel.topic);
    EXPECT_EQ(channel.message_encoding, "flatbuffer");
    EXPECT_TRUE(channel.metadata.empty());
  }
  EXPECT_THAT(topics, ElementsAre("head/head", "head/head_tracked", "hands/left_hand", "hands/left_hand_tracked",
                                  "hands/right_hand", "hands/right_hand_tracked", "controllers/left_controller",
                                  "controllers/left_controller_tracked", "controllers/right_controller",
                                  "controllers/right_controller_tracked", "pedals/pedals", "pedals/pedals_tracked"));
  EXPECT_EQ(reader.FindSchema(reader.FindChannel("hands/right_hand_tracked")->schema_id)->name, "core.HandPoseRecord");
  EXPECT_EQ(reader.FindSchema(reader.FindChannel("pedals/pedals_tracked")->schema_id)->name,
            "core.Generic3AxisPedalOutputRecord");

  ASSERT_EQ(reader.messages().size(), static_cast<std::size_t>(kFrames) * 6 * 2);
  // log_time = publish_time = available time; one sequence counter per device group (upstream: per
  // McapTrackerChannels), from 0, advanced by every message: in file order each group's messages count 0, 1, 2, ...
  const std::uint16_t right_hand = reader.FindChannel("hands/right_hand")->id;
  const std::uint16_t pedals_tracked = reader.FindChannel("pedals/pedals_tracked")->id;
  std::map<std::string, std::uint32_t> next_sequence;  // by device group: the topic's base
  std::vector<std::uint32_t> right_hand_sequences;
  std::size_t pedal_index = 0;
  for (const mcap::McapMessage& message : reader.messages()) {
    EXPECT_EQ(message.publish_time, message.log_time);
    const std::string& topic = reader.FindChannel(message.channel_id)->topic;
    EXPECT_EQ(message.sequence, next_sequence[topic.substr(0, topic.find('/'))]++) << topic;
    if (message.channel_id == right_hand) right_hand_sequences.push_back(message.sequence);
    if (message.channel_id == pedals_tracked) {
      EXPECT_EQ(message.sequence, 2 * pedal_index + 1);  // after its frame's pedals/pedals message
      EXPECT_EQ(message.log_time, static_cast<std::uint64_t>(recorded.pedals[pedal_index].timestamp.available_ns));
      ++pedal_index;
    }
  }
  EXPECT_EQ(pedal_index, static_cast<std::size_t>(kFrames));
  constexpr auto kTwoTopics = static_cast<std::uint32_t>(2 * kFrames);  // a device's plain and tracked topics
  EXPECT_THAT(next_sequence, ElementsAre(Pair("controllers", 2 * kTwoTopics), Pair("hands", 2 * kTwoTopics),
                                         Pair("head", kTwoTopics), Pair("pedals", kTwoTopics)));
  ASSERT_EQ(right_hand_sequences.size(), static_cast<std::size_t>(kFrames));
  // The hands share a counter: left_hand 0, left_hand_tracked 1, right_hand 2, right_hand_tracked 3, left_hand 4, ...
  EXPECT_EQ(right_hand_sequences[0], 2u);
  EXPECT_EQ(right_hand_sequences[1], 6u);
}

TEST(XrRecorderTest, OptionsChooseDevicesBasesAndTopics) {
  const std::string path = ScratchPath("pedals_only.mcap");
  mcap::XrRecorderOptions options;
  options.head = options.hands = options.controllers = false;
  options.pedals_base = "foot";
  options.write_all = false;
  {
    mcap::XrRecorder recorder(path, options);
    SampleMaker make(kSeed);
    recorder.Write(make.Pedal(kStartNs));
    EXPECT_THAT([&] { recorder.Write(make.Head(kStartNs)); },
                ThrowsMessage<tb::Error>(HasSubstr("a head sample, but the head device is not enabled")));
    EXPECT_THAT([&] { recorder.Write(make.Pedal(-1)); },
                ThrowsMessage<tb::Error>(HasSubstr("topic 'foot/pedals': negative available time -1 ns")));
    recorder.Close();
  }
  const mcap::McapReader reader = mcap::McapReader::Open(path);
  ASSERT_EQ(reader.channels().size(), 1u);
  EXPECT_EQ(reader.channels()[0].topic, "foot/pedals_tracked");
  EXPECT_EQ(reader.messages().size(), 1u);

  options.write_tracked = false;
  EXPECT_THAT([&] { mcap::XrRecorder(ScratchPath("none.mcap"), options); },
              ThrowsMessage<tb::Error>(HasSubstr("neither the plain nor the _tracked topics are enabled")));
}

TEST(XrTraceTest, LoadsEveryDeviceFromTheTrackedTopics) {
  const std::string path = ScratchPath("xr.mcap");
  const Recorded recorded = WriteEveryDevice(path, 60);
  const XrTrace trace = LoadXrTrace(path, {.strict = true});
  EXPECT_TRUE(trace.recovery_note.empty());
  EXPECT_EQ(trace.head.topic, "head/head_tracked");
  EXPECT_EQ(trace.pedals.topic, "pedals/pedals_tracked");
  EXPECT_EQ(SamplesOf(trace.head), recorded.head);
  EXPECT_EQ(SamplesOf(trace.left_hand), recorded.left_hand);
  EXPECT_EQ(SamplesOf(trace.right_hand), recorded.right_hand);
  EXPECT_EQ(SamplesOf(trace.left_controller), recorded.left_controller);
  EXPECT_EQ(SamplesOf(trace.right_controller), recorded.right_controller);
  EXPECT_EQ(SamplesOf(trace.pedals), recorded.pedals);
  EXPECT_EQ(&trace.hand(Side::kRight), &trace.right_hand);
  EXPECT_EQ(&trace.controller(Side::kLeft), &trace.left_controller);
}

TEST(XrTraceTest, FallsBackToThePlainTopicsIsaacTeleopWrites) {
  const std::string path = ScratchPath("plain.mcap");
  mcap::XrRecorderOptions options;
  options.write_tracked = false;  // head, hands and controllers as upstream records them
  options.hands = options.pedals = false;
  {
    mcap::XrRecorder recorder(path, options);
    SampleMaker make(kSeed);
    recorder.Write(make.Head(kStartNs));
    recorder.Write(make.Controller(kStartNs), Side::kRight);
    recorder.Close();
  }
  const XrTrace trace = LoadXrTrace(path);
  EXPECT_EQ(trace.head.topic, "head/head");
  EXPECT_EQ(trace.right_controller.topic, "controllers/right_controller");
  EXPECT_EQ(trace.head.size(), 1u);
  EXPECT_EQ(trace.right_controller.size(), 1u);
  EXPECT_TRUE(trace.left_controller.empty());
  EXPECT_TRUE(trace.left_hand.empty());
  EXPECT_TRUE(trace.left_hand.topic.empty());
}

TEST(XrTraceTest, TruncatedFileIsRefusedWhenStrictAndRecoveredOtherwise) {
  const std::string path = ScratchPath("full.mcap");
  mcap::XrRecorderOptions options;
  options.writer.chunk_size = 8 * 1024;  // several chunks, so the cut keeps some
  const Recorded recorded = WriteEveryDevice(path, 80, options);
  const mcap::McapReader full = mcap::McapReader::Open(path);
  ASSERT_GT(full.chunks().size(), 4u);
  const mcap::McapChunkInfo cut_chunk = full.chunks()[3];
  std::vector<std::uint8_t> bytes = ReadBytes(path);
  bytes.resize(cut_chunk.offset + cut_chunk.length / 2);  // the recorder died inside the fourth chunk
  const std::string cut = ScratchPath("cut.mcap");
  WriteBytes(cut, bytes);

  EXPECT_THAT([&] { LoadXrTrace(cut, {.strict = true}); },
              ThrowsMessage<tb::Error>(HasSubstr("truncated: file ends at byte offset")));
  const XrTrace trace = LoadXrTrace(cut);
  EXPECT_THAT(trace.recovery_note, HasSubstr("'" + cut + "' was cut short: "));
  EXPECT_THAT(trace.recovery_note, HasSubstr("inside a Chunk record that starts at byte offset " +
                                             std::to_string(cut_chunk.offset)));
  EXPECT_THAT(trace.recovery_note, HasSubstr(std::to_string(trace.head.size()) + " head, "));
  EXPECT_FALSE(trace.head.empty());
  EXPECT_LT(trace.head.size(), recorded.head.size());
  EXPECT_TRUE(IsPrefix(SamplesOf(trace.head), recorded.head));
  EXPECT_TRUE(IsPrefix(SamplesOf(trace.left_hand), recorded.left_hand));
  EXPECT_TRUE(IsPrefix(SamplesOf(trace.right_controller), recorded.right_controller));
  EXPECT_TRUE(IsPrefix(SamplesOf(trace.pedals), recorded.pedals));
}

TEST(XrTraceTest, BadFilesNameTheFileAndTopic) {
  const std::string corrupt = ScratchPath("corrupt.mcap");
  {
    mcap::McapWriter writer(corrupt);
    const std::uint16_t schema =
        writer.AddSchema(mcap::kHeadSchemaName, mcap::kFlatbufferEncoding, mcap::HeadBinarySchema());
    const std::uint16_t channel = writer.AddChannel(schema, "head/head_tracked", mcap::kFlatbufferEncoding);
    const std::vector<std::uint8_t> garbage(12, 0xFF);
    writer.WriteMessage(channel, 7, 1234, 1234, garbage);
    writer.Close();
  }
  EXPECT_THAT([&] { LoadXrTrace(corrupt); },
              ThrowsMessage<tb::Error>(HasSubstr("LoadXrTrace(): '" + corrupt +
                                                 "' topic 'head/head_tracked' message 7 at log time 1234: "
                                                 "DecodeHeadRecord(): a 12-byte message is not a valid "
                                                 "core.HeadPoseRecord")));

  const std::string wrong_schema = ScratchPath("wrong_schema.mcap");
  {
    mcap::McapWriter writer(wrong_schema);
    const std::uint16_t schema =
        writer.AddSchema(mcap::kHandSchemaName, mcap::kFlatbufferEncoding, mcap::HandBinarySchema());
    writer.AddChannel(schema, "pedals/pedals_tracked", mcap::kFlatbufferEncoding);
    writer.Close();
  }
  EXPECT_THAT([&] { LoadXrTrace(wrong_schema); },
              ThrowsMessage<tb::Error>(HasSubstr("'" + wrong_schema + "' topic 'pedals/pedals_tracked' is not "
                                                 "core.Generic3AxisPedalOutputRecord in flatbuffer encoding "
                                                 "(schema 'core.HandPoseRecord'")));

  const std::string no_xr = ScratchPath("no_xr.mcap");
  {
    mcap::McapWriter writer(no_xr);
    writer.AddChannel(0, "leader/joint_state", mcap::kFlatbufferEncoding);
    writer.Close();
  }
  EXPECT_THAT([&] { LoadXrTrace(no_xr); },
              ThrowsMessage<tb::Error>(HasSubstr("'" + no_xr + "' has no XR topic (head/head_tracked, ")));
  EXPECT_THAT([&] { LoadXrTrace(ScratchPath("missing.mcap")); },
              ThrowsMessage<tb::Error>(HasSubstr("missing.mcap")));
}

TEST(XrSeriesTest, SampleAtIsTheLatestAtOrBeforeAndDoesNotAllocate) {
  XrSeries<PedalSample> stream;
  EXPECT_EQ(stream.SampleAt(0), nullptr);
  const std::vector<std::int64_t> times = {100, 200, 200, 350};
  for (std::size_t i = 0; i < times.size(); ++i) {
    PedalSample sample;
    sample.present = i != 3;  // the device went inactive at 350
    sample.rudder = static_cast<float>(i);
    sample.timestamp.available_ns = times[i];
    stream.samples.push_back({times[i], sample});
  }
  EXPECT_EQ(stream.SampleAt(99), nullptr);
  EXPECT_EQ(stream.SampleAt(100)->rudder, 0.f);  // exactly at a sample
  EXPECT_EQ(stream.SampleAt(199)->rudder, 0.f);  // between: the earlier one
  EXPECT_EQ(stream.SampleAt(200)->rudder, 2.f);  // equal times: the last of them
  EXPECT_EQ(stream.SampleAt(349)->rudder, 2.f);
  EXPECT_FALSE(stream.SampleAt(350)->present);   // an absent sample is what replay sees
  EXPECT_FALSE(stream.SampleAt(1'000'000)->present);

  const std::string path = ScratchPath("xr.mcap");
  WriteEveryDevice(path, 30);
  const XrTrace trace = LoadXrTrace(path);
  const std::int64_t end = kStartNs + 31 * kStepNs;
  float sum = 0.f;
  const long allocations = tb::testing::CountAllocations([&] {
    for (std::int64_t t = kStartNs - kStepNs; t < end; t += kStepNs / 3) {
      if (const HandSample* hand = trace.left_hand.SampleAt(t); hand != nullptr && hand->present) {
        sum += hand->joints[0].radius;
      }
      if (const ControllerSample* c = trace.right_controller.SampleAt(t)) sum += c->trigger;
    }
  });
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(sum, 0.f);
}

TEST(XrSeriesTest, EncodeAndDecodeDoNotAllocateOnceWarm) {
  SampleMaker make(kSeed);
  mcap::XrEncoder encoder;
  const HandSample hand = make.Hand(kStartNs);
  const ControllerSample controller = make.Controller(kStartNs);
  HandSample hand_out;
  ControllerSample controller_out;
  mcap::DecodeHandRecord(encoder.Encode(hand), hand_out);  // warm-up: the builder grows once
  const long allocations = tb::testing::CountAllocations([&] {
    for (int i = 0; i < 100; ++i) {
      mcap::DecodeHandRecord(encoder.Encode(hand), hand_out);
      mcap::DecodeControllerRecord(encoder.Encode(controller), controller_out);
    }
  });
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(hand_out, hand);
}

}  // namespace
}  // namespace tb::devices
