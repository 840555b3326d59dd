// RMSE, MAE, max abs and p95 on errors with known statistics, and angle wrapping to (-pi, pi].

#include "sim/scoring/error_stats.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"

namespace tb::scoring {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

constexpr double kPi = std::numbers::pi;
constexpr double kTol = 1e-12;

TEST(WrapAngleTest, ShortWayRound) {
  EXPECT_NEAR(WrapAngle(2.0 * kPi - 0.1), -0.1, kTol);
  EXPECT_NEAR(WrapAngle(-(2.0 * kPi - 0.1)), 0.1, kTol);
  EXPECT_NEAR(WrapAngle(0.3), 0.3, kTol);
  EXPECT_NEAR(WrapAngle(7.0 * kPi + 0.2), -kPi + 0.2, kTol);
}

TEST(WrapAngleTest, HalfOpenInterval) {
  // -pi belongs to the other end: (-pi, pi].
  EXPECT_DOUBLE_EQ(WrapAngle(kPi), kPi);
  EXPECT_DOUBLE_EQ(WrapAngle(-kPi), kPi);
  EXPECT_DOUBLE_EQ(WrapAngle(3.0 * kPi), kPi);
  for (double a = -20.0; a <= 20.0; a += 0.01) {
    const double w = WrapAngle(a);
    EXPECT_GT(w, -kPi);
    EXPECT_LE(w, kPi);
    EXPECT_NEAR(std::cos(w), std::cos(a), 1e-9);
    EXPECT_NEAR(std::sin(w), std::sin(a), 1e-9);
  }
}

TEST(ErrorStatsTest, ConstantOffsetGivesTheOffsetEverywhere) {
  constexpr double kOffset = 0.0375;
  std::vector<double> reference(500);
  std::vector<double> response(500);
  for (std::size_t k = 0; k < reference.size(); ++k) {
    reference[k] = 0.8 * std::sin(0.05 * static_cast<double>(k));
    response[k] = reference[k] - kOffset;
  }
  const ErrorStats stats = TrackingErrorStats(reference, response, /*is_angle=*/true);
  EXPECT_EQ(stats.num_samples, 500u);
  EXPECT_NEAR(stats.rmse, kOffset, kTol);
  EXPECT_NEAR(stats.mae, kOffset, kTol);
  EXPECT_NEAR(stats.max_abs, kOffset, kTol);
  EXPECT_NEAR(stats.p95_abs, kOffset, kTol);
}

TEST(ErrorStatsTest, KnownValues) {
  const std::vector<double> errors = {1.0, -2.0, 3.0, -4.0};
  const ErrorStats stats = ComputeErrorStats(errors);
  EXPECT_NEAR(stats.rmse, std::sqrt(30.0 / 4.0), kTol);
  EXPECT_NEAR(stats.mae, 2.5, kTol);
  EXPECT_NEAR(stats.max_abs, 4.0, kTol);
  // Sorted |e| = {1, 2, 3, 4}; rank 0.95 * 3 = 2.85 lies between 3 and 4.
  EXPECT_NEAR(stats.p95_abs, 3.85, kTol);
}

TEST(ErrorStatsTest, P95OfUniformRamp) {
  // |e| = 0, 1, ..., 100: the 95th percentile is exactly 95.
  std::vector<double> errors;
  for (int k = 100; k >= 0; --k) errors.push_back(k % 2 == 0 ? k : -k);
  EXPECT_NEAR(ComputeErrorStats(errors).p95_abs, 95.0, kTol);
}

TEST(ErrorStatsTest, AngleErrorsWrap) {
  // Reference just under +pi, follower just over -pi: 0.1 rad apart the short way, 2*pi - 0.1 the long way.
  const std::vector<double> reference = {kPi - 0.05};
  const std::vector<double> response = {-kPi + 0.05};
  EXPECT_NEAR(TrackingErrors(reference, response, /*is_angle=*/true)[0], -0.1, kTol);
  EXPECT_NEAR(TrackingErrors(reference, response, /*is_angle=*/false)[0], 2.0 * kPi - 0.1, kTol);
  EXPECT_NEAR(TrackingErrorStats(reference, response, true).rmse, 0.1, kTol);
}

TEST(ErrorStatsTest, RejectsBadInput) {
  const std::vector<double> three = {1.0, 2.0, 3.0};
  const std::vector<double> two = {1.0, 2.0};
  const std::vector<double> empty;
  const std::vector<double> with_nan = {1.0, std::numeric_limits<double>::quiet_NaN()};
  const std::vector<double> with_inf = {std::numeric_limits<double>::infinity(), 1.0};
  EXPECT_THAT([&] { TrackingErrors(three, two, true); },
              ThrowsMessage<Error>(HasSubstr("TrackingErrors(): reference has 3 samples but response has 2")));
  EXPECT_THAT([&] { TrackingErrors(empty, empty, true); },
              ThrowsMessage<Error>(HasSubstr("TrackingErrors(): reference is empty")));
  EXPECT_THAT([&] { ComputeErrorStats(empty); },
              ThrowsMessage<Error>(HasSubstr("ComputeErrorStats(): errors is empty")));
  EXPECT_THAT([&] { ComputeErrorStats(with_nan); },
              ThrowsMessage<Error>(HasSubstr("errors[1] is nan; samples must be finite")));
  EXPECT_THAT([&] { TrackingErrors(two, with_inf, true); },
              ThrowsMessage<Error>(HasSubstr("response[0] is inf")));
}

}  // namespace
}  // namespace tb::scoring
