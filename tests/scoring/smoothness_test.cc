// Log dimensionless jerk against its analytic minimum-jerk value, and jump and stall counts on constructed signals.

#include "sim/scoring/smoothness.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"

namespace tb::scoring {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

constexpr double kPi = std::numbers::pi;

// Minimum-jerk point-to-point movement x = A (10 s^3 - 15 s^4 + 6 s^5), s = t / T. Its peak speed is 1.875 A / T
// (s = 1/2) and integral of jerk^2 is 720 A^2 / T^5, so T^3 / v_peak^2 * integral = 720 / 1.875^2 = 204.8 and
// LDJ = -ln(204.8), independent of A and T.
const double kMinimumJerkLdj = -std::log(204.8);

struct Movement {
  std::vector<std::int64_t> t_ns;
  std::vector<double> x;
};

Movement MinimumJerk(double amplitude, double duration_s, double rate_hz) {
  Movement m;
  const int n = static_cast<int>(std::lround(duration_s * rate_hz)) + 1;
  for (int k = 0; k < n; ++k) {
    const double s = k / (n - 1.0);
    m.t_ns.push_back(std::llround(k / rate_hz * 1e9));
    m.x.push_back(amplitude * (10 * s * s * s - 15 * s * s * s * s + 6 * s * s * s * s * s));
  }
  return m;
}

TEST(LogDimensionlessJerkTest, MinimumJerkMatchesItsAnalyticValue) {
  // A quintic fit reproduces the quintic exactly, so what remains is the trapezoid sum and the sampled peak speed.
  constexpr double kExactFitTol = 1e-4;
  const Movement m = MinimumJerk(0.8, 2.0, 500.0);
  const std::optional<double> ldj = LogDimensionlessJerk(m.t_ns, m.x, {.smoothing_order = 5});
  ASSERT_TRUE(ldj.has_value());
  EXPECT_NEAR(*ldj, kMinimumJerkLdj, kExactFitTol);

  // The default cubic fit over 100 ms is biased by the quintic's constant fifth derivative: a few percent in the
  // jerk integral, hundredths in LDJ.
  constexpr double kCubicFitTol = 0.05;
  EXPECT_NEAR(*LogDimensionlessJerk(m.t_ns, m.x), kMinimumJerkLdj, kCubicFitTol);
}

TEST(LogDimensionlessJerkTest, IndependentOfAmplitudeAndDuration) {
  constexpr double kTol = 1e-4;
  const Movement small_slow = MinimumJerk(0.05, 4.0, 200.0);
  const Movement large_fast = MinimumJerk(2.5, 0.8, 1000.0);
  EXPECT_NEAR(*LogDimensionlessJerk(small_slow.t_ns, small_slow.x, {.smoothing_order = 5}), kMinimumJerkLdj, kTol);
  EXPECT_NEAR(*LogDimensionlessJerk(large_fast.t_ns, large_fast.x, {.smoothing_order = 5}), kMinimumJerkLdj, kTol);
}

TEST(LogDimensionlessJerkTest, StraightLineIn3dEqualsTheSameMovementIn1d) {
  const Movement m = MinimumJerk(1.0, 2.0, 200.0);
  const Eigen::Vector3d direction = Eigen::Vector3d(0.3, -0.2, 0.1);
  Eigen::MatrixXd positions(static_cast<Eigen::Index>(m.x.size()), 3);
  for (std::size_t k = 0; k < m.x.size(); ++k) {
    positions.row(static_cast<Eigen::Index>(k)) = (Eigen::Vector3d(0.1, 0.2, 0.3) + m.x[k] * direction).transpose();
  }
  EXPECT_NEAR(*LogDimensionlessJerk(m.t_ns, positions), *LogDimensionlessJerk(m.t_ns, m.x), 1e-9);
}

TEST(LogDimensionlessJerkTest, NoiseMakesItWorse) {
  const Movement clean = MinimumJerk(0.8, 2.0, 200.0);
  Movement noisy = clean;
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 0.002);  // rad: a few encoder ticks
  for (double& x : noisy.x) x += noise(rng);
  const double clean_ldj = *LogDimensionlessJerk(clean.t_ns, clean.x);
  const double noisy_ldj = *LogDimensionlessJerk(noisy.t_ns, noisy.x);
  EXPECT_LT(noisy_ldj, clean_ldj - 1.0);
}

TEST(LogDimensionlessJerkTest, UnevenSamplingIsResampled) {
  // The same movement on a jittered clock scores close to the uniform one.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(-0.001, 0.001);
  Movement uneven;
  for (int k = 0; k <= 400; ++k) {
    const double t = k == 0 || k == 400 ? k * 0.005 : k * 0.005 + jitter(rng);
    const double s = t / 2.0;
    uneven.t_ns.push_back(std::llround(t * 1e9));
    uneven.x.push_back(0.8 * (10 * s * s * s - 15 * s * s * s * s + 6 * s * s * s * s * s));
  }
  EXPECT_NEAR(*LogDimensionlessJerk(uneven.t_ns, uneven.x), kMinimumJerkLdj, 0.1);
}

TEST(LogDimensionlessJerkTest, StillSeriesHasNoValue) {
  const Movement m = MinimumJerk(0.0, 1.0, 100.0);
  EXPECT_FALSE(LogDimensionlessJerk(m.t_ns, m.x).has_value());
}

TEST(LogDimensionlessJerkTest, SeriesShorterThanTheSmoothingWindowHasNoValue) {
  // The default 0.1 s window is 11 samples at 100 Hz: 10 samples cannot be fitted, 11 can.
  const Movement ten = MinimumJerk(1.0, 0.09, 100.0);
  ASSERT_EQ(ten.x.size(), 10u);
  EXPECT_FALSE(LogDimensionlessJerk(ten.t_ns, ten.x).has_value());
  const Movement eleven = MinimumJerk(1.0, 0.1, 100.0);
  ASSERT_EQ(eleven.x.size(), 11u);
  EXPECT_TRUE(LogDimensionlessJerk(eleven.t_ns, eleven.x).has_value());
}

TEST(LogDimensionlessJerkTest, RejectsBadInput) {
  const Movement m = MinimumJerk(1.0, 0.05, 100.0);  // 6 samples
  EXPECT_THAT([&] { LogDimensionlessJerk(m.t_ns, m.x, {.smoothing_order = 2}); },
              ThrowsMessage<Error>(HasSubstr("smoothing_order is 2; expected >= 3")));
  std::vector<double> with_nan = m.x;
  with_nan[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT([&] { LogDimensionlessJerk(m.t_ns, with_nan); },
              ThrowsMessage<Error>(HasSubstr("positions[2] is nan")));
  const std::vector<double> too_few(5, 0.0);
  EXPECT_THAT([&] { LogDimensionlessJerk(m.t_ns, too_few); },
              ThrowsMessage<Error>(HasSubstr("t_ns has 6 samples but positions has 5")));
}

TEST(CountJumpsTest, CountsStepsAboveTheThreshold) {
  // A slow ramp (0.01 rad per tick) with three 0.2 rad steps.
  std::vector<double> x;
  double value = 0.0;
  for (int k = 0; k < 100; ++k) {
    value += 0.01;
    if (k == 20 || k == 50 || k == 51) value += 0.2;
    x.push_back(value);
  }
  EXPECT_EQ(CountJumps(x, 0.05, false), 3);
  EXPECT_EQ(CountJumps(x, 0.5, false), 0);
}

TEST(CountJumpsTest, WrapAroundIsNotAJump) {
  // Crossing +pi to -pi is 0.04 rad of real motion for an angle, a 2*pi - 0.04 jump for a linear signal.
  const std::vector<double> x = {kPi - 0.06, kPi - 0.02, -kPi + 0.02, -kPi + 0.06};
  EXPECT_EQ(CountJumps(x, 0.05, /*is_angle=*/true), 0);
  EXPECT_EQ(CountJumps(x, 0.05, /*is_angle=*/false), 1);
}

TEST(CountJumpsTest, RejectsBadThreshold) {
  const std::vector<double> x = {0.0, 1.0};
  EXPECT_THAT([&] { CountJumps(x, 0.0, true); },
              ThrowsMessage<Error>(HasSubstr("CountJumps(): threshold is 0; expected a finite value > 0")));
}

TEST(CountStallsTest, CountsRunsOfAtLeastMinIntervals) {
  // 100 Hz; the command ramps at 1 rad/s. The follower tracks it but sticks for ticks 20-44 (25 intervals: a
  // stall) and 60-64 (5 intervals: shorter than min_intervals = 10, not a stall).
  std::vector<std::int64_t> t_ns;
  std::vector<double> command;
  std::vector<double> follower;
  for (int k = 0; k < 100; ++k) {
    t_ns.push_back(k * 10'000'000LL);
    command.push_back(0.01 * k);
    if ((k >= 20 && k <= 44)) {
      follower.push_back(0.01 * 19);
    } else if (k >= 60 && k <= 64) {
      follower.push_back(0.01 * 59);
    } else {
      follower.push_back(0.01 * k);
    }
  }
  const StallStats stats = CountStalls(t_ns, command, follower, {}, true);
  EXPECT_EQ(stats.count, 1);
  EXPECT_EQ(stats.stalled_intervals, 25);
  EXPECT_NEAR(stats.longest_s, 0.25, 1e-12);
  // A still command never stalls its follower.
  const std::vector<double> still(100, 0.3);
  EXPECT_EQ(CountStalls(t_ns, still, still, {}, true).count, 0);
  // With min_intervals = 5 the short one counts too.
  const StallStats loose = CountStalls(t_ns, command, follower, {.min_intervals = 5}, true);
  EXPECT_EQ(loose.count, 2);
  EXPECT_EQ(loose.stalled_intervals, 30);
}

TEST(CountStallsTest, RejectsBadInput) {
  const std::vector<std::int64_t> t_ns = {0, 10};
  const std::vector<double> two = {0.0, 1.0};
  const std::vector<double> three = {0.0, 1.0, 2.0};
  EXPECT_THAT([&] { CountStalls(t_ns, two, three, {}, true); },
              ThrowsMessage<Error>(HasSubstr("CountStalls(): command has 2 samples but follower has 3")));
  EXPECT_THAT([&] { CountStalls(t_ns, two, two, {.min_intervals = 0}, true); },
              ThrowsMessage<Error>(HasSubstr("min_intervals = 0; expected speeds >= 0 and min_intervals >= 1")));
}

}  // namespace
}  // namespace tb::scoring
