// The one stream syntax of `run --stream`, `record --device` and `convert`: every form parses to what it names, a
// file whose extension says nothing is refused with the syntax, and the devices made from it are the real ones.

#include "sim/cli/stream_spec.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "devices/replay/trace_replay.h"
#include "retarget/core/error.h"
#include "tests/support/repo.h"

namespace tb::cli {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

TEST(StreamSpecTest, EveryFormParses) {
  EXPECT_EQ(ParseStreamSpec("synthetic", "--s").kind, StreamKind::kSynthetic);
  EXPECT_EQ(ParseStreamSpec("synthetic", "--s").profile, devices::LeaderProfile::kUpstream);
  EXPECT_EQ(ParseStreamSpec("synthetic:chirp", "--s").profile, devices::LeaderProfile::kChirp);
  const StreamSpec csv = ParseStreamSpec("csv:dir/a.trace", "--s");
  EXPECT_EQ(csv.kind, StreamKind::kCsv);
  EXPECT_EQ(csv.path, "dir/a.trace");
  const StreamSpec mcap = ParseStreamSpec("mcap:rec.mcap#leader/joint_state_tracked", "--s");
  EXPECT_EQ(mcap.kind, StreamKind::kMcap);
  EXPECT_EQ(mcap.path, "rec.mcap");
  EXPECT_EQ(mcap.topic, "leader/joint_state_tracked");
  EXPECT_EQ(ParseStreamSpec("so101:/dev/ttyACM0", "--s").path, "/dev/ttyACM0");
  EXPECT_EQ(ParseStreamSpec("emulated", "--s").kind, StreamKind::kEmulated);
  EXPECT_EQ(ParseStreamSpec("x/y.csv", "--s").kind, StreamKind::kCsv);
  EXPECT_EQ(ParseStreamSpec("x/y.mcap", "--s").kind, StreamKind::kMcap);
  EXPECT_TRUE(ParseStreamSpec("x/y.mcap", "--s").is_file());
  EXPECT_FALSE(ParseStreamSpec("emulated", "--s").is_file());
}

TEST(StreamSpecTest, WhatIsNotAStreamIsRefusedWithTheSyntax) {
  EXPECT_THAT([] { ParseStreamSpec("trace.txt", "record: --device"); },
              ThrowsMessage<tb::Error>(HasSubstr("record: --device 'trace.txt': not a stream; expected synthetic[")));
  EXPECT_THAT([] { ParseStreamSpec("csv:", "--stream"); },
              ThrowsMessage<tb::Error>(HasSubstr("--stream 'csv:': csv: needs a file")));
  EXPECT_THAT([] { ParseStreamSpec("so101:", "--stream"); }, ThrowsMessage<tb::Error>(HasSubstr("needs a serial port")));
  EXPECT_THAT([] { ParseStreamSpec("synthetic:wiggle", "--stream"); },
              ThrowsMessage<tb::Error>(HasSubstr("unknown profile 'wiggle'")));
}

TEST(StreamSpecTest, DevicesAreMadeAndTraceFilesLoadedAtOnce) {
  StreamOptions options;
  options.gripper_scale = 0.5;
  const std::unique_ptr<devices::LeaderDevice> csv = MakeLeaderDevice(
      ParseStreamSpec(tb::testing::Repo("recordings/so101_bipu_startled.csv"), "--s"), options);
  const auto* replay = dynamic_cast<const devices::TraceReplay*>(csv.get());
  ASSERT_NE(replay, nullptr);
  EXPECT_EQ(replay->trace().frames.size(), 566u);
  // The first row's gripper column (1.459088 rad) times the gripper scale.
  EXPECT_NEAR(replay->trace().frames.front().Find("gripper")->position, 1.459088 * 0.5, 1e-12);
  EXPECT_THAT([&] { MakeLeaderDevice(ParseStreamSpec("missing.mcap", "--s"), options); },
              ThrowsMessage<tb::Error>(HasSubstr("missing.mcap")));
}

}  // namespace
}  // namespace tb::cli
