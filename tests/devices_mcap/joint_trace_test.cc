// Joint states in MCAP (Isaac Teleop's layout), CSV import/export, the replay device's sim-time semantics and the
// synthetic leader.

#include <cmath>
#include <numbers>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "devices/mcap/joint_state_codec.h"
#include "devices/mcap/joint_state_recorder.h"
#include "devices/mcap/mcap_reader.h"
#include "devices/replay/csv_trace.h"
#include "devices/replay/joint_trace.h"
#include "devices/profile_leader.h"
#include "devices/replay/trace_replay.h"
#include "retarget/core/error.h"
#include "tests/devices_mcap/mcap_test_util.h"

namespace tb::devices {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using tb::testing::ReadText;
using tb::testing::ScratchPath;

constexpr double kFloatTol = 1e-6;  // positions travel as float32 in the FlatBuffer

std::string Recording(const std::string& name) { return std::string(TB_SOURCE_DIR) + "/recordings/" + name; }

JointStateFrame MakeFrame(std::int64_t t_ns, double base) {
  JointStateFrame frame;
  frame.device_id = "so101_leader";
  frame.sample_time_ns = t_ns;
  frame.arrival_time_ns = t_ns + 500;
  for (int i = 0; i < 3; ++i) {
    JointSample joint;
    joint.name = "j" + std::to_string(i);
    joint.position = base + i;
    joint.valid = i != 1;
    frame.joints.push_back(joint);
  }
  return frame;
}

void WriteText(const std::string& path, const std::string& text) {
  std::vector<std::uint8_t> bytes(text.begin(), text.end());
  tb::testing::WriteBytes(path, bytes);
}

TEST(JointStateCodecTest, EncodeDecodeRoundTrip) {
  mcap::JointStateEncoder encoder;
  JointStateFrame in = MakeFrame(123, 0.25);
  in.joints[2].has_velocity = true;
  in.joints[2].velocity = -1.5;
  const auto data = encoder.Encode(in);
  JointStateFrame out;
  ASSERT_TRUE(mcap::DecodeJointStateRecord(data, out));
  EXPECT_EQ(out.device_id, "so101_leader");
  EXPECT_EQ(out.sample_time_ns, 123);
  EXPECT_EQ(out.arrival_time_ns, 623);
  ASSERT_EQ(out.joints.size(), 3u);
  EXPECT_EQ(out.joints[1].name, "j1");
  EXPECT_FALSE(out.joints[1].valid);
  EXPECT_TRUE(out.joints[0].valid);
  EXPECT_DOUBLE_EQ(out.joints[2].position, 2.25);
  EXPECT_TRUE(out.joints[2].has_velocity);
  EXPECT_DOUBLE_EQ(out.joints[2].velocity, -1.5);
  const std::vector<std::uint8_t> garbage = {1, 2, 3};
  EXPECT_THAT([&] { mcap::DecodeJointStateRecord(garbage, out); },
              ThrowsMessage<tb::Error>(HasSubstr("is not a valid core.JointStateOutputRecord")));
}

TEST(JointStateCodecTest, BinarySchemaIsABfbs) {
  const auto bfbs = mcap::JointStateBinarySchema();
  ASSERT_GT(bfbs.size(), 8u);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(bfbs.data()) + 4, 4), "BFBS");
}

TEST(JointStateRecorderTest, IsaacTeleopLayout) {
  const std::string path = ScratchPath("rec.mcap");
  {
    mcap::JointStateRecorder recorder(path);
    for (int i = 0; i < 10; ++i) recorder.Write(MakeFrame(1000 * (i + 1), 0.1 * i));
    recorder.Close();
  }
  const mcap::McapReader reader = mcap::McapReader::Open(path, {.allow_recovery = false});
  EXPECT_EQ(reader.profile(), "teleop");
  ASSERT_EQ(reader.schemas().size(), 1u);
  EXPECT_EQ(reader.schemas()[0].name, "core.JointStateOutputRecord");
  EXPECT_EQ(reader.schemas()[0].encoding, "flatbuffer");
  const mcap::McapChannel* all = reader.FindChannel("leader/joint_state");
  const mcap::McapChannel* tracked = reader.FindChannel("leader/joint_state_tracked");
  ASSERT_NE(all, nullptr);
  ASSERT_NE(tracked, nullptr);
  EXPECT_EQ(all->message_encoding, "flatbuffer");
  EXPECT_EQ(reader.messages().size(), 20u);
  EXPECT_EQ(reader.messages()[0].log_time, 1500u);  // the arrival time
  EXPECT_EQ(reader.messages()[0].sequence, 0u);  // every message its own number, on both topics
  EXPECT_EQ(reader.messages()[1].sequence, 1u);
  const JointTrace trace = LoadMcapTrace(path);
  ASSERT_EQ(trace.frames.size(), 10u);
  EXPECT_NEAR(trace.frames[9].joints[0].position, 0.9, kFloatTol);
  const JointStateFrame negative = MakeFrame(-5000, 0);
  mcap::JointStateRecorder recorder(ScratchPath("neg.mcap"));
  EXPECT_THAT([&] { recorder.Write(negative); }, ThrowsMessage<tb::Error>(HasSubstr("negative arrival time")));
  EXPECT_THAT([&] { LoadMcapTrace(path, {.topic = "nope"}); },
              ThrowsMessage<tb::Error>(HasSubstr("has no topic 'nope'; topics: [leader/joint_state, "
                                                 "leader/joint_state_tracked]")));
}

// Upstream's McapTrackerChannels numbers messages `sequence_++` per write, from 0, one counter for the tracker's
// topics: read back, the file's messages count 0, 1, 2, ... in file order, alternating between the two topics.
TEST(JointStateRecorderTest, EveryMessageHasItsOwnSequenceNumber) {
  constexpr int kFrames = 2000;  // several chunks, so the count runs across chunk boundaries
  const std::string both_path = ScratchPath("sequence_both.mcap");
  const std::string tracked_path = ScratchPath("sequence_tracked.mcap");
  {
    mcap::JointStateRecorderOptions small_chunks;
    small_chunks.writer.chunk_size = 4096;
    mcap::JointStateRecorder both(both_path, small_chunks);
    mcap::JointStateRecorderOptions tracked_only = small_chunks;
    tracked_only.write_all = false;
    mcap::JointStateRecorder tracked(tracked_path, tracked_only);
    for (int i = 0; i < kFrames; ++i) {
      both.Write(MakeFrame(1000 * (i + 1), 0.001 * i));
      tracked.Write(MakeFrame(1000 * (i + 1), 0.001 * i));
    }
    both.Close();
    tracked.Close();
  }
  const mcap::McapReader both = mcap::McapReader::Open(both_path, {.allow_recovery = false});
  ASSERT_GT(both.chunks().size(), 2u);
  const std::uint16_t all_id = both.FindChannel("leader/joint_state")->id;
  const std::uint16_t tracked_id = both.FindChannel("leader/joint_state_tracked")->id;
  ASSERT_EQ(both.messages().size(), 2u * kFrames);
  for (std::size_t i = 0; i < both.messages().size(); ++i) {
    const mcap::McapMessage& message = both.messages()[i];
    ASSERT_EQ(message.sequence, i) << "message " << i;
    ASSERT_EQ(message.channel_id, i % 2 == 0 ? all_id : tracked_id) << "message " << i;
  }
  const mcap::McapReader tracked = mcap::McapReader::Open(tracked_path, {.allow_recovery = false});
  ASSERT_EQ(tracked.messages().size(), static_cast<std::size_t>(kFrames));
  for (std::size_t i = 0; i < tracked.messages().size(); ++i) {
    ASSERT_EQ(tracked.messages()[i].sequence, i) << "message " << i;  // one topic: no gaps
  }
}

TEST(CsvTraceTest, RealRecordingRoundTripsExactly) {
  for (const std::string name : {"so101_bipu_startled.csv", "so101_cute_tapochek_ahe.csv"}) {
    const JointTrace trace = LoadCsvTrace(Recording(name));
    EXPECT_GT(trace.frames.size(), 500u);
    const std::string out = ScratchPath(name);
    SaveCsvTrace(trace, out);
    EXPECT_EQ(ReadText(out), ReadText(Recording(name))) << name;
  }
}

TEST(CsvTraceTest, CsvToMcapToCsv) {
  const std::string source = Recording("so101_bipu_startled.csv");
  const JointTrace csv = LoadCsvTrace(source);
  EXPECT_NEAR(csv.frames[0].joints[5].position, 1.459088, 1e-12);  // the gripper, in radians like every joint
  const std::string mcap_path = ScratchPath("startled.mcap");
  SaveMcapTrace(csv, mcap_path);
  const JointTrace back = LoadMcapTrace(mcap_path);
  ASSERT_EQ(back.frames.size(), csv.frames.size());
  for (std::size_t i = 0; i < csv.frames.size(); ++i) {
    EXPECT_EQ(back.frames[i].sample_time_ns, csv.frames[i].sample_time_ns);
    for (std::size_t j = 0; j < csv.frames[i].joints.size(); ++j) {
      EXPECT_EQ(back.frames[i].joints[j].name, csv.frames[i].joints[j].name);
      EXPECT_NEAR(back.frames[i].joints[j].position, csv.frames[i].joints[j].position, kFloatTol);
    }
  }
  const std::string csv_path = ScratchPath("startled.csv");
  SaveCsvTrace(back, csv_path);
  const JointTrace again = LoadCsvTrace(csv_path);
  for (std::size_t i = 0; i < csv.frames.size(); ++i) {
    for (std::size_t j = 0; j < csv.frames[i].joints.size(); ++j) {
      EXPECT_NEAR(again.frames[i].joints[j].position, csv.frames[i].joints[j].position, kFloatTol);
    }
  }
}

TEST(CsvTraceTest, FormatErrorsNameFileAndLine) {
  const std::string path = ScratchPath("bad.csv");
  WriteText(path, "t_s,a,b\n0.0,1,2\n0.1,1\n");
  EXPECT_THAT([&] { LoadCsvTrace(path); }, ThrowsMessage<tb::Error>(HasSubstr("line 3: expected 3 fields, got 2")));
  WriteText(path, "t_s,a\n0.1,1\n0.1,2\n");
  EXPECT_THAT([&] { LoadCsvTrace(path); }, ThrowsMessage<tb::Error>(HasSubstr("line 3: time 0.1 s does not increase")));
  WriteText(path, "time,a\n0.1,1\n");
  EXPECT_THAT([&] { LoadCsvTrace(path); }, ThrowsMessage<tb::Error>(HasSubstr("line 1: the header must be 't_s,")));
  WriteText(path, "t_s,a\n0.1,x\n");
  EXPECT_THAT([&] { LoadCsvTrace(path); }, ThrowsMessage<tb::Error>(HasSubstr("column 'a' is not a number: 'x'")));
  WriteText(path, "t_s,a\n0.1,inf\n");
  EXPECT_THAT([&] { LoadCsvTrace(path); }, ThrowsMessage<tb::Error>(HasSubstr("column 'a' is not finite")));
  EXPECT_THAT([&] { LoadCsvTrace(ScratchPath("missing.csv")); },
              ThrowsMessage<tb::Error>(HasSubstr("cannot read CSV trace '" + ScratchPath("missing.csv") +
                                                 "': no such file")));
  // A blank line is where something was deleted: refused, not skipped.
  WriteText(path, "t_s,a\n0.1,1\n\n0.2,2\n");
  EXPECT_THAT([&] { LoadCsvTrace(path); },
              ThrowsMessage<tb::Error>(HasSubstr("'" + path + "' line 3: blank; a trace has one sample per line")));
  WriteText(path, "t_s,a,b,a\n0.1,1,2,3\n");
  EXPECT_THAT([&] { LoadCsvTrace(path); }, ThrowsMessage<tb::Error>(HasSubstr("line 1: joint 'a' appears twice")));
}

JointTrace FourSamples() {
  JointTrace trace;
  for (int i = 0; i < 4; ++i) trace.frames.push_back(MakeFrame(5'000'000 + 10'000'000 * i, i));
  return trace;
}

TEST(TraceReplayTest, SimTimeNewestSampleAtOrBeforeNow) {
  TraceReplay replay(FourSamples());
  replay.Open();
  replay.Activate();
  JointStateFrame frame;
  constexpr std::int64_t kStart = 1'000'000'000;
  ASSERT_EQ(replay.Read(kStart, frame), ReadStatus::kOk);  // the first Read is t = 0
  EXPECT_EQ(frame.sample_time_ns, kStart);
  EXPECT_EQ(frame.arrival_time_ns, kStart);
  EXPECT_DOUBLE_EQ(frame.joints[0].position, 0.0);
  EXPECT_EQ(replay.Read(kStart + 9'999'999, frame), ReadStatus::kNoData);
  EXPECT_DOUBLE_EQ(frame.joints[0].position, 0.0);  // unchanged
  ASSERT_EQ(replay.Read(kStart + 10'000'000, frame), ReadStatus::kOk);
  EXPECT_DOUBLE_EQ(frame.joints[0].position, 1.0);
  ASSERT_EQ(replay.Read(kStart + 35'000'000, frame), ReadStatus::kOk);  // sample 2 was stepped over
  EXPECT_DOUBLE_EQ(frame.joints[0].position, 3.0);
  EXPECT_EQ(frame.sample_time_ns, kStart + 30'000'000);
  EXPECT_EQ(replay.skipped_samples(), 1);
  EXPECT_EQ(replay.Read(kStart + 40'000'000, frame), ReadStatus::kEndOfStream);
  EXPECT_EQ(replay.counters().ok_reads, 3);
}

TEST(TraceReplayTest, LoopStartsOver) {
  TraceReplay replay(FourSamples(), {.loop = true});
  replay.Open();
  replay.Activate();
  JointStateFrame frame;
  for (int pass = 0; pass < 2; ++pass) {
    for (int i = 0; i < 4; ++i) {
      ASSERT_EQ(replay.Read((pass * 4 + i) * 10'000'000, frame), ReadStatus::kOk) << pass << " " << i;
      EXPECT_DOUBLE_EQ(frame.joints[0].position, i);
    }
  }
}

TEST(TraceReplayTest, ReplaysFilesAndReportsErrors) {
  TraceReplay csv(Recording("so101_cute_tapochek_ahe.csv"));
  csv.Open();
  csv.Activate();
  JointStateFrame frame;
  std::int64_t ok = 0;
  for (std::int64_t t = 0; t < 10'000'000'000; t += 5'000'000) {
    const ReadStatus status = csv.Read(t, frame);
    if (status == ReadStatus::kEndOfStream) break;
    if (status == ReadStatus::kOk) ++ok;
  }
  EXPECT_EQ(ok + csv.skipped_samples(), 592);
  EXPECT_EQ(csv.device_id(), "so101_leader");
  TraceReplay missing(ScratchPath("missing.mcap"));
  EXPECT_THAT([&] { missing.Open(); }, ThrowsMessage<tb::Error>(HasSubstr("missing.mcap")));
  TraceReplay empty(JointTrace{});
  EXPECT_THAT([&] { empty.Open(); }, ThrowsMessage<tb::Error>(HasSubstr("holds no samples")));
}

TEST(SyntheticLeaderTest, UpstreamSignalAt90Hz) {
  ProfileLeader leader(ProfileLeaderConfig{});
  leader.Open();
  leader.Activate();
  JointStateFrame frame;
  ASSERT_EQ(leader.Read(0, frame), ReadStatus::kOk);
  ASSERT_EQ(frame.joints.size(), 6u);
  EXPECT_EQ(frame.joints[5].name, "gripper");
  for (int i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(frame.joints[i].position, 0.6 * std::sin(0.5 * i));
  EXPECT_DOUBLE_EQ(frame.joints[5].position, 0.5);
  EXPECT_EQ(leader.Read(5'000'000, frame), ReadStatus::kNoData);
  ASSERT_EQ(leader.Read(std::llround(10 * 1e9 / 90), frame), ReadStatus::kOk);
  EXPECT_DOUBLE_EQ(frame.joints[0].position, 0.6 * std::sin(2 * std::numbers::pi * 10 / 90));
  EXPECT_EQ(frame.sample_time_ns, std::llround(10 * 1e9 / 90));
}

}  // namespace
}  // namespace tb::devices
