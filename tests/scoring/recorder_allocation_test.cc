// Recorder::Record() is on the closed loop's per-tick path, which must not allocate (design guide §6.2).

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
                     .record_leader = true, .record_ee_pose = true});
  std::array<double, 2> command{};
  std::array<double, 2> follower{};
  std::array<double, 7> pose = {0.1, 0.2, 0.3, 0.0, 0.0, 0.0, 1.0};
  const long allocations = tb::testing::CountAllocations([&] {
    for (int k = 0; k < kTicks; ++k) {
      command[0] = std::sin(0.01 * k);
      follower[1] = std::cos(0.01 * k);
      pose[0] = 0.1 + 0.001 * k;
      recorder.Record({.t_ns = k * 10'000'000LL, .command = command, .follower = follower, .leader = command,
                       .ee_target = pose, .ee_achieved = pose});
    }
  });
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(recorder.num_ticks(), static_cast<std::size_t>(kTicks));
  // Scoring afterwards works on what was recorded.
  EXPECT_TRUE(recorder.Compute().ee.has_value());
}

}  // namespace
}  // namespace tb::scoring
