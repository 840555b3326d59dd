// Lag by cross-correlation: pure delays of a sine and a chirp (uniform and jittered clocks), the no-estimate cases,
// and the lag-compensated RMSE.

#include "sim/scoring/lag.h"

#include <cmath>
#include <cstdint>
#include <functional>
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
constexpr double kDelayS = 0.120;

// Samples f at n ticks of period_s (uniform clock).
struct Series {
  std::vector<std::int64_t> t_ns;
  std::vector<double> reference;
  std::vector<double> response;
};

Series Sample(const std::function<double(double)>& f, double period_s, int n, double delay_s) {
  Series s;
  for (int k = 0; k < n; ++k) {
    const double t = k * period_s;
    s.t_ns.push_back(std::llround(t * 1e9));
    s.reference.push_back(f(t));
    s.response.push_back(f(t - delay_s));
  }
  return s;
}

double Sine(double t) { return 0.7 * std::sin(2.0 * kPi * 0.3 * t) + 0.2; }

// A linear chirp from 0.2 Hz to 1.5 Hz over 20 s: no period repeats inside the 0-500 ms window.
double Chirp(double t) {
  constexpr double kF0 = 0.2;
  constexpr double kRate = (1.5 - 0.2) / 20.0;
  return 0.5 * std::sin(2.0 * kPi * (kF0 * t + 0.5 * kRate * t * t));
}

TEST(EstimateLagTest, PureDelayOfSineWithinOneSample) {
  constexpr double kPeriodS = 1.0 / 90.0;  // upstream's synthetic leader rate; 120 ms is 10.8 samples
  const Series s = Sample(Sine, kPeriodS, 900, kDelayS);
  const LagEstimate lag = EstimateLag(s.t_ns, s.reference, s.response);
  ASSERT_EQ(lag.status, LagStatus::kOk) << LagStatusName(lag.status);
  ASSERT_TRUE(lag.lag_s.has_value());
  EXPECT_NEAR(*lag.lag_s, kDelayS, kPeriodS);
  EXPECT_GT(lag.peak_correlation, 0.999);
  EXPECT_NEAR(lag.step_s, kPeriodS, 1e-9);
}

TEST(EstimateLagTest, PureDelayOfChirpWithinOneSample) {
  constexpr double kPeriodS = 0.01;
  const Series s = Sample(Chirp, kPeriodS, 2000, kDelayS);
  const LagEstimate lag = EstimateLag(s.t_ns, s.reference, s.response);
  ASSERT_EQ(lag.status, LagStatus::kOk) << LagStatusName(lag.status);
  EXPECT_NEAR(*lag.lag_s, kDelayS, kPeriodS);
  EXPECT_GT(lag.peak_correlation, 0.99);
}

TEST(EstimateLagTest, PureDelayOnJitteredClock) {
  // A recorded trace: intervals 10 ms +/- 4 ms. The search resamples at the median interval.
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> jitter(-0.004, 0.004);
  Series s;
  double t = 0.0;
  for (int k = 0; k < 1500; ++k) {
    s.t_ns.push_back(std::llround(t * 1e9));
    s.reference.push_back(Chirp(t));
    s.response.push_back(Chirp(t - kDelayS));
    t += 0.01 + jitter(rng);
  }
  const LagEstimate lag = EstimateLag(s.t_ns, s.reference, s.response);
  ASSERT_EQ(lag.status, LagStatus::kOk) << LagStatusName(lag.status);
  EXPECT_NEAR(*lag.lag_s, kDelayS, lag.step_s);
}

TEST(EstimateLagTest, SeveralJointsShareOneLag) {
  constexpr double kPeriodS = 0.01;
  constexpr int kTicks = 1000;
  Eigen::MatrixXd reference(kTicks, 3);
  Eigen::MatrixXd response(kTicks, 3);
  std::vector<std::int64_t> t_ns;
  for (int k = 0; k < kTicks; ++k) {
    const double t = k * kPeriodS;
    t_ns.push_back(std::llround(t * 1e9));
    for (int j = 0; j < 3; ++j) {
      reference(k, j) = std::sin(2.0 * kPi * 0.25 * t + 0.5 * j);
      response(k, j) = std::sin(2.0 * kPi * 0.25 * (t - kDelayS) + 0.5 * j);
    }
  }
  response.col(2).setConstant(0.3);  // a still joint must not drag the shared estimate
  const LagEstimate lag = EstimateLag(t_ns, reference, response);
  ASSERT_EQ(lag.status, LagStatus::kOk) << LagStatusName(lag.status);
  EXPECT_NEAR(*lag.lag_s, kDelayS, kPeriodS);
}

TEST(EstimateLagTest, StillSignalGivesNoEstimate) {
  const Series moving = Sample(Sine, 0.01, 500, kDelayS);
  const std::vector<double> still(500, 0.4);
  const LagEstimate still_reference = EstimateLag(moving.t_ns, still, still);
  EXPECT_EQ(still_reference.status, LagStatus::kStillSignal);
  EXPECT_FALSE(still_reference.lag_s.has_value());
  EXPECT_EQ(still_reference.peak_correlation, 0.0);
  // A follower that never moves while the command does has no delay either.
  const LagEstimate still_response = EstimateLag(moving.t_ns, moving.reference, still);
  EXPECT_EQ(still_response.status, LagStatus::kStillSignal);
  EXPECT_FALSE(still_response.lag_s.has_value());
}

TEST(EstimateLagTest, UnrelatedSignalsGiveLowCorrelation) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.1);
  Series s;
  for (int k = 0; k < 1000; ++k) {
    s.t_ns.push_back(k * 10'000'000LL);
    s.reference.push_back(noise(rng));
    s.response.push_back(noise(rng));
  }
  const LagEstimate lag = EstimateLag(s.t_ns, s.reference, s.response);
  EXPECT_EQ(lag.status, LagStatus::kLowCorrelation);
  EXPECT_FALSE(lag.lag_s.has_value());
  EXPECT_LT(lag.peak_correlation, 0.5);
}

TEST(EstimateLagTest, DelayBeyondTheWindowIsFlagged) {
  // 0.8 s on a slow sine: the correlation still climbs at the 0.5 s edge.
  const Series s = Sample([](double t) { return std::sin(2.0 * kPi * 0.1 * t); }, 0.01, 3000, 0.8);
  const LagEstimate lag = EstimateLag(s.t_ns, s.reference, s.response);
  EXPECT_EQ(lag.status, LagStatus::kPeakAtWindowEdge);
  EXPECT_FALSE(lag.lag_s.has_value());
  // A wider window finds it.
  const LagEstimate wide = EstimateLag(s.t_ns, s.reference, s.response, {.max_lag_s = 1.0});
  ASSERT_EQ(wide.status, LagStatus::kOk);
  EXPECT_NEAR(*wide.lag_s, 0.8, 0.01);
}

TEST(EstimateLagTest, SeriesShorterThanTwiceTheWindowIsTooShort) {
  const Series s = Sample(Sine, 0.01, 80, kDelayS);  // 0.8 s against a 0.5 s window
  EXPECT_EQ(EstimateLag(s.t_ns, s.reference, s.response).status, LagStatus::kTooShort);
}

TEST(EstimateLagTest, ZeroDelayIsZero) {
  const Series s = Sample(Chirp, 0.01, 1000, 0.0);
  const LagEstimate lag = EstimateLag(s.t_ns, s.reference, s.response);
  ASSERT_EQ(lag.status, LagStatus::kOk);
  EXPECT_NEAR(*lag.lag_s, 0.0, 1e-12);
  EXPECT_NEAR(lag.peak_correlation, 1.0, 1e-12);
}

// A servo faster than one tick: 4 ms at 100 Hz. With the window starting at 0 the peak would sit on its edge; the
// window reaches below zero, so the peak is interior and the parabola refines it to a fraction of the 10 ms step.
constexpr double kSubTickDelayS = 0.004;
// Parabolic refinement of a sampled sine correlation: within a millisecond of the truth at 100 Hz.
constexpr double kSubTickTolS = 1e-3;

TEST(EstimateLagTest, DelayShorterThanOneTickIsRefinedNotZero) {
  const Series s = Sample(Chirp, 0.01, 1000, kSubTickDelayS);
  const LagEstimate lag = EstimateLag(s.t_ns, s.reference, s.response);
  ASSERT_EQ(lag.status, LagStatus::kOk) << LagStatusName(lag.status);
  EXPECT_NEAR(*lag.lag_s, kSubTickDelayS, kSubTickTolS);
  EXPECT_GT(*lag.lag_s, 0.0);
}

TEST(EstimateLagTest, ALeadBeyondTheWindowsLowerEndIsFlagged) {
  // The response 100 ms ahead of the reference: past the -50 ms end of the window.
  const Series s = Sample(Chirp, 0.01, 2000, -0.1);
  const LagEstimate lag = EstimateLag(s.t_ns, s.reference, s.response);
  EXPECT_EQ(lag.status, LagStatus::kPeakAtWindowEdge);
  EXPECT_FALSE(lag.lag_s.has_value());
  // A small lead inside the window is measured, negative.
  const Series lead = Sample(Chirp, 0.01, 2000, -0.02);
  const LagEstimate small = EstimateLag(lead.t_ns, lead.reference, lead.response);
  ASSERT_EQ(small.status, LagStatus::kOk);
  EXPECT_NEAR(*small.lag_s, -0.02, kSubTickTolS);
}

TEST(LagCompensatedRmseTest, ANegativeShiftComparesWithTheEarlierResponse) {
  const Series s = Sample(Sine, 0.01, 1000, -0.05);  // the response leads by 5 samples
  EXPECT_NEAR(LagCompensatedRmse(s.t_ns, s.reference, s.response, -0.05, true), 0.0, 1e-9);
}

TEST(EstimateLagTest, StatusNames) {
  EXPECT_EQ(LagStatusName(LagStatus::kOk), "ok");
  EXPECT_EQ(LagStatusName(LagStatus::kStillSignal), "still_signal");
  EXPECT_EQ(LagStatusName(LagStatus::kPeakAtWindowEdge), "peak_at_window_edge");
}

TEST(LagCompensatedRmseTest, RemovesAPureDelay) {
  constexpr double kPeriodS = 0.01;
  const Series s = Sample(Sine, kPeriodS, 1000, kDelayS);
  const LagEstimate lag = EstimateLag(s.t_ns, s.reference, s.response);
  ASSERT_TRUE(lag.lag_s.has_value());
  const double plain = LagCompensatedRmse(s.t_ns, s.reference, s.response, 0.0, true);
  const double compensated = LagCompensatedRmse(s.t_ns, s.reference, s.response, *lag.lag_s, true);
  // The delay alone costs about 0.7 * 2*pi*0.3 Hz * 0.12 s / sqrt(2) = 0.11 rad; what is left is interpolation.
  EXPECT_GT(plain, 0.1);
  EXPECT_LT(compensated, 1e-3);
  // With the exact shift (a whole number of samples) nothing is left.
  EXPECT_NEAR(LagCompensatedRmse(s.t_ns, s.reference, s.response, kDelayS, true), 0.0, 1e-9);
}

TEST(LagCompensatedRmseTest, ConstantOffsetSurvivesTheShift) {
  const Series s = Sample(Sine, 0.01, 1000, kDelayS);
  std::vector<double> offset = s.response;
  for (double& v : offset) v -= 0.05;
  EXPECT_NEAR(LagCompensatedRmse(s.t_ns, s.reference, offset, kDelayS, true), 0.05, 1e-9);
}

TEST(LagTest, RejectsBadInput) {
  const Series s = Sample(Sine, 0.01, 100, kDelayS);
  const std::vector<double> short_response(99, 0.0);
  std::vector<double> with_nan = s.response;
  with_nan[5] = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::int64_t> backwards = s.t_ns;
  backwards[3] = backwards[2];
  EXPECT_THAT([&] { EstimateLag(s.t_ns, s.reference, short_response); },
              ThrowsMessage<Error>(HasSubstr("EstimateLag(): reference has 100 samples but response has 99")));
  EXPECT_THAT([&] { EstimateLag(s.t_ns, s.reference, with_nan); },
              ThrowsMessage<Error>(HasSubstr("EstimateLag(): response[5] is nan")));
  EXPECT_THAT([&] { EstimateLag(backwards, s.reference, s.response); },
              ThrowsMessage<Error>(HasSubstr("t_ns[3] = 20000000 is not after t_ns[2] = 20000000")));
  EXPECT_THAT([&] { EstimateLag({}, std::span<const double>(), std::span<const double>()); },
              ThrowsMessage<Error>(HasSubstr("EstimateLag(): expected at least 2 timestamps, got 0")));
  EXPECT_THAT([&] { EstimateLag(s.t_ns, s.reference, s.response, {.max_lag_s = -1.0}); },
              ThrowsMessage<Error>(HasSubstr("max_lag_s is -1")));
  EXPECT_THAT([&] { LagCompensatedRmse(s.t_ns, s.reference, s.response, 5.0, true); },
              ThrowsMessage<Error>(HasSubstr("no samples overlap")));
  EXPECT_THAT([&] { LagCompensatedRmse(s.t_ns, s.reference, s.response, -5.0, true); },
              ThrowsMessage<Error>(HasSubstr("no samples overlap")));
  EXPECT_THAT([&] { LagCompensatedRmse(s.t_ns, s.reference, s.response, std::nan(""), true); },
              ThrowsMessage<Error>(HasSubstr("lag_s is nan; expected a finite value")));
  EXPECT_THAT([&] { EstimateLag(s.t_ns, s.reference, s.response, {.min_lag_s = 0.01}); },
              ThrowsMessage<Error>(HasSubstr("min_lag_s is 0.01; expected a finite value <= 0")));
}

}  // namespace
}  // namespace tb::scoring
