// The replay and recording per-frame paths do not allocate once warmed up (like MuJoCo, which makes no memory
// allocations after initialization).

#include <cmath>

#include <gtest/gtest.h>

#include "devices/mcap/joint_state_codec.h"
#include "devices/profile_leader.h"
#include "devices/replay/trace_replay.h"
#include "tests/support/counting_allocator.h"

namespace tb::devices {
namespace {

TEST(ReplayAllocationTest, ReadDoesNotAllocateAfterWarmUp) {
  JointTrace trace;
  ProfileLeader source(ProfileLeaderConfig{});
  source.Open();
  source.Activate();
  for (int f = 0; f < 200; ++f) {
    JointStateFrame frame;
    source.Read(std::llround(f * 1e9 / 90.0), frame);
    frame.device_id = "so101_leader_with_a_long_device_id";  // beyond the small-string buffer
    frame.sample_time_ns = f * 10'000'000LL;
    trace.frames.push_back(frame);
  }
  TraceReplay replay(std::move(trace));
  replay.Open();
  replay.Activate();
  JointStateFrame frame;
  ASSERT_EQ(replay.Read(0, frame), ReadStatus::kOk);  // warm-up: the frame grows once
  const long allocations = tb::testing::CountAllocations([&] {
    for (std::int64_t t = 5'000'000; t < 1'990'000'000; t += 5'000'000) replay.Read(t, frame);
  });
  EXPECT_EQ(allocations, 0);
}

TEST(ReplayAllocationTest, SyntheticReadAndEncodeDoNotAllocate) {
  ProfileLeader leader(ProfileLeaderConfig{});
  leader.Open();
  leader.Activate();
  mcap::JointStateEncoder encoder;
  JointStateFrame frame;
  leader.Read(0, frame);
  encoder.Encode(frame);
  const long allocations = tb::testing::CountAllocations([&] {
    for (std::int64_t f = 1; f < 500; ++f) {
      leader.Read(f * 11'111'112, frame);
      encoder.Encode(frame);
    }
  });
  EXPECT_EQ(allocations, 0);
}

}  // namespace
}  // namespace tb::devices
