// Recorder::Record() is on the closed loop's per-tick path, which must not allocate (like MuJoCo's step after
// initialization).

#include <array>
#include <cmath>
#include <cstdint>

#include <gtest/gtest.h>

#include "sim/scoring/recorder.h"
#include "tests/support/counting_allocator.h"

namespace tb::scoring {
namespace {

TEST(RecorderAllocationTest, RecordDoesNotAllocate) {
  constexpr int kTicks = 2000;
  Recorder recorder({.joints = {{.name = "a"}, {.name = "b"}}, .capacity_ticks = kTicks, .nominal_period_s = 0.01,
                     .record_leader = true});
  std::array<double, 2> command{};
  std::array<double, 2> follower{};
  const long allocations = tb::testing::CountAllocations([&] {
    for (int k = 0; k < kTicks; ++k) {
      command[0] = std::sin(0.01 * k);
      follower[1] = std::cos(0.01 * k);
      recorder.Record({.t_ns = k * 10'000'000LL, .command = command, .follower = follower, .leader = command});
    }
  });
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(recorder.num_ticks(), static_cast<std::size_t>(kTicks));
  // Scoring afterwards works on what was recorded.
  EXPECT_EQ(recorder.Compute().num_ticks, static_cast<std::size_t>(kTicks));
}

}  // namespace
}  // namespace tb::scoring
