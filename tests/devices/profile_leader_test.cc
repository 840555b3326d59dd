// ProfileLeader: upstream's synthetic leader values, the other profiles' shapes, and sampling on the loop clock.

#include "devices/profile_leader.h"

#include <cmath>
#include <numbers>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"

namespace tb::devices {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

constexpr double kTol = 1e-12;
constexpr std::int64_t kMs = 1'000'000;

TEST(ProfileLeaderTest, UpstreamSyntheticLeaderFormula) {
  ProfileLeaderConfig config;
  for (int f : {0, 1, 17, 45, 89, 90, 1234}) {
    const double t = f / 90.0;
    for (std::size_t i = 0; i < 5; ++i) {
      EXPECT_NEAR(ProfileValue(config, i, t), 0.6 * std::sin(2 * std::numbers::pi * f / 90.0 + 0.5 * double(i)), kTol);
    }
    EXPECT_NEAR(ProfileValue(config, 5, t), 0.5 * (1 + std::sin(2 * std::numbers::pi * f / 90.0)), kTol);
  }
}

TEST(ProfileLeaderTest, StepChirpAndSweepShapes) {
  ProfileLeaderConfig step{.profile = LeaderProfile::kStep, .amplitude = 0.4, .step_time_s = 1.0};
  EXPECT_EQ(ProfileValue(step, 0, 0.999), 0.0);
  EXPECT_EQ(ProfileValue(step, 0, 1.0), 0.4);
  EXPECT_EQ(ProfileValue(step, 5, 1.0), 1.0);  // the gripper closes fully

  ProfileLeaderConfig chirp{.profile = LeaderProfile::kChirp, .chirp_start_hz = 1.0, .chirp_end_hz = 1.0};
  EXPECT_NEAR(ProfileValue(chirp, 0, 0.25), 0.6, kTol);  // f0 == f1: a plain 1 Hz sine

  ProfileLeaderConfig sweep{.profile = LeaderProfile::kSweep, .duration_s = 6.0};
  EXPECT_NEAR(ProfileValue(sweep, 2, 2.25), 0.6, kTol);  // joint 2's slot is [2, 3) s; a quarter period in
  EXPECT_EQ(ProfileValue(sweep, 1, 2.25), 0.0);
}

TEST(ProfileLeaderTest, SamplesAtItsRateOnTheLoopClock) {
  ProfileLeader leader({.rate_hz = 100.0});
  leader.Open();
  leader.Activate();
  JointStateFrame frame;
  EXPECT_EQ(leader.Read(0, frame), ReadStatus::kOk);
  EXPECT_EQ(frame.joints.size(), 6u);
  EXPECT_EQ(frame.joints[0].name, "shoulder_pan");
  EXPECT_EQ(leader.Read(5 * kMs, frame), ReadStatus::kNoData);
  EXPECT_EQ(leader.Read(10 * kMs, frame), ReadStatus::kOk);
  EXPECT_EQ(frame.sample_time_ns, 10 * kMs);
  EXPECT_EQ(leader.Read(35 * kMs, frame), ReadStatus::kOk);  // a slow loop gets the latest sample, 30 ms
  EXPECT_EQ(frame.sample_time_ns, 30 * kMs);
  EXPECT_EQ(leader.counters().ok_reads, 3);
}

TEST(ProfileLeaderTest, Errors) {
  EXPECT_THAT([] { (void)ParseLeaderProfile("square"); },
              ThrowsMessage<Error>(HasSubstr("unknown profile 'square'; expected one of [upstream, step, chirp, sweep]")));
  EXPECT_THAT([] { ProfileLeader({.rate_hz = 0.0}); }, ThrowsMessage<Error>(HasSubstr("rate_hz must be > 0")));
}

}  // namespace
}  // namespace tb::devices
