// Achieved cadence on uniform and uneven ticks.

#include "sim/scoring/cadence.h"

#include <cstdint>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"

namespace tb::scoring {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

constexpr double kTolS = 1e-12;
constexpr std::int64_t kMs = 1'000'000;

TEST(CadenceTest, UniformTicks) {
  std::vector<std::int64_t> t;
  for (std::int64_t k = 0; k < 101; ++k) t.push_back(5 * kMs + k * 10 * kMs);
  const CadenceStats stats = ComputeCadence(t, 0.01);
  EXPECT_EQ(stats.num_intervals, 100u);
  EXPECT_NEAR(stats.mean_s, 0.01, kTolS);
  EXPECT_NEAR(stats.p95_s, 0.01, kTolS);
  EXPECT_NEAR(stats.max_s, 0.01, kTolS);
  EXPECT_NEAR(stats.min_s, 0.01, kTolS);
  EXPECT_NEAR(stats.achieved_hz, 100.0, 1e-9);
  EXPECT_EQ(stats.late_intervals, 0u);
}

TEST(CadenceTest, UnevenTicks) {
  // Intervals 10, 10, 10, 30, 10 ms against a 10 ms period: one overrun.
  const std::vector<std::int64_t> t = {0, 10 * kMs, 20 * kMs, 30 * kMs, 60 * kMs, 70 * kMs};
  const CadenceStats stats = ComputeCadence(t, 0.01);
  EXPECT_EQ(stats.num_intervals, 5u);
  EXPECT_NEAR(stats.mean_s, 0.014, kTolS);
  EXPECT_NEAR(stats.max_s, 0.030, kTolS);
  EXPECT_NEAR(stats.min_s, 0.010, kTolS);
  // Sorted {10, 10, 10, 10, 30}: rank 0.95 * 4 = 3.8, so 10 + 0.8 * 20 ms.
  EXPECT_NEAR(stats.p95_s, 0.026, kTolS);
  EXPECT_NEAR(stats.achieved_hz, 1.0 / 0.014, 1e-9);
  EXPECT_EQ(stats.late_intervals, 1u);
  // A looser late factor forgives the 3x interval.
  EXPECT_EQ(ComputeCadence(t, 0.01, 3.5).late_intervals, 0u);
}

TEST(CadenceTest, RejectsBadInput) {
  const std::vector<std::int64_t> one = {0};
  const std::vector<std::int64_t> repeated = {0, 10 * kMs, 10 * kMs};
  const std::vector<std::int64_t> good = {0, 10 * kMs};
  EXPECT_THAT([&] { ComputeCadence(one, 0.01); },
              ThrowsMessage<Error>(HasSubstr("ComputeCadence(): expected at least 2 timestamps, got 1")));
  EXPECT_THAT([&] { ComputeCadence(repeated, 0.01); },
              ThrowsMessage<Error>(HasSubstr("t_ns[2] = 10000000 is not after t_ns[1] = 10000000")));
  EXPECT_THAT([&] { ComputeCadence(good, 0.0); },
              ThrowsMessage<Error>(HasSubstr("nominal_period_s is 0; expected > 0")));
  EXPECT_THAT([&] { ComputeCadence(good, 0.01, 1.0); },
              ThrowsMessage<Error>(HasSubstr("late_factor is 1; expected > 1")));
}

}  // namespace
}  // namespace tb::scoring
