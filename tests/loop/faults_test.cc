// FaultyLink: each fault on a constructed stream with a known answer, determinism, and the error messages.

#include "sim/loop/faults.h"

#include <cmath>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"

namespace tb::loop {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

constexpr std::int64_t kPeriodNs = 10'000'000;  // a 100 Hz stream
constexpr double kExact = 0.0;

struct Output {
  std::vector<std::int64_t> sample_times;  // per tick: the production time of what was delivered, or -1
  std::vector<double> first_values;
};

// Pushes sample k (value k, produced at k * period) and pops at the same tick, for `ticks` ticks.
Output RunLink(FaultConfig config, int ticks, std::vector<std::string> channels = {"a", "b"}) {
  FaultyLink link(std::move(config), channels, 64);
  Output out;
  std::vector<double> values(channels.size());
  std::vector<std::uint8_t> valid(channels.size());
  for (int k = 0; k < ticks; ++k) {
    std::vector<double> in(channels.size(), static_cast<double>(k));
    link.Push(k * kPeriodNs, in);
    std::int64_t t = -1;
    if (link.Pop(k * kPeriodNs, values, valid, t)) {
      out.sample_times.push_back(t);
      out.first_values.push_back(values[0]);
    } else {
      out.sample_times.push_back(-1);
      out.first_values.push_back(NAN);
    }
  }
  return out;
}

TEST(FaultyLinkTest, NoFaultsPassesSamplesThrough) {
  const Output out = RunLink({}, 5);
  EXPECT_THAT(out.sample_times, ::testing::ElementsAre(0, kPeriodNs, 2 * kPeriodNs, 3 * kPeriodNs, 4 * kPeriodNs));
}

TEST(FaultyLinkTest, FixedDelayShiftsByWholeSamples) {
  const Output out = RunLink({.delay_s = 0.03}, 6);  // 3 periods
  EXPECT_THAT(out.sample_times, ::testing::ElementsAre(-1, -1, -1, 0, kPeriodNs, 2 * kPeriodNs));
}

TEST(FaultyLinkTest, JitterDelaysWithinBoundsAndNeverReorders) {
  const Output out = RunLink({.jitter_s = 0.025, .seed = 7}, 400);
  std::int64_t previous = -1;
  int delivered = 0;
  for (std::size_t k = 0; k < out.sample_times.size(); ++k) {
    const std::int64_t t = out.sample_times[k];
    if (t < 0) continue;
    ++delivered;
    EXPECT_GT(t, previous);                                                 // in order, each new
    EXPECT_LE(static_cast<std::int64_t>(k) * kPeriodNs - t, 25'000'000 + kPeriodNs);  // at most jitter (+ one tick)
    previous = t;
  }
  EXPECT_GT(delivered, 100);
}

TEST(FaultyLinkTest, DropoutRateMatchesItsProbability) {
  const int kTicks = 20000;
  FaultyLink link({.dropout_probability = 0.2, .seed = 3}, {"a"}, 4);
  std::vector<double> v(1);
  std::vector<std::uint8_t> ok(1);
  std::int64_t t = 0;
  for (int k = 0; k < kTicks; ++k) {
    const double in = k;
    link.Push(k * kPeriodNs, std::span<const double>(&in, 1));
    link.Pop(k * kPeriodNs, v, ok, t);
  }
  const double rate = static_cast<double>(link.counters().dropped) / kTicks;
  EXPECT_NEAR(rate, 0.2, 0.01);  // 20000 Bernoulli draws: 3 sigma is 0.0085
  EXPECT_EQ(link.counters().dropped + link.counters().delivered, kTicks);
}

TEST(FaultyLinkTest, BurstsLoseRunsOfTheConfiguredLength) {
  const Output out = RunLink({.burst_probability = 0.05, .burst_length = 4, .seed = 11}, 2000);
  int run = 0;
  std::vector<int> runs;
  for (std::int64_t t : out.sample_times) {
    if (t < 0) {
      ++run;
    } else if (run > 0) {
      runs.push_back(run);
      run = 0;
    }
  }
  ASSERT_FALSE(runs.empty());
  for (int r : runs) EXPECT_EQ(r % 4, 0) << "a burst (or back-to-back bursts) loses 4 samples each";
}

TEST(FaultyLinkTest, OffsetAndSignFlipActOnTheirChannelOnly) {
  FaultyLink link({.offsets = {{"b", 0.5}}, .sign_flips = {"a"}}, {"a", "b"}, 4);
  const std::vector<double> in{0.3, 0.3};
  std::vector<double> out(2);
  std::vector<std::uint8_t> valid(2);
  std::int64_t t = 0;
  link.Push(0, in);
  ASSERT_TRUE(link.Pop(0, out, valid, t));
  EXPECT_NEAR(out[0], -0.3, kExact);
  EXPECT_NEAR(out[1], 0.8, 1e-15);
}

// A mis-calibration applies scale first, then sign and offset: sign * scale * value + offset.
TEST(FaultyLinkTest, ScaleActsBeforeTheOffsetOnItsChannelOnly) {
  FaultyLink link({.offsets = {{"a", 0.2}}, .scales = {{"a", 0.9}, {"c", 2.0}}, .sign_flips = {"c"}}, {"a", "b", "c"}, 4);
  const std::vector<double> in{0.5, 0.5, 0.5};
  std::vector<double> out(3);
  std::vector<std::uint8_t> valid(3);
  std::int64_t t = 0;
  link.Push(0, in);
  ASSERT_TRUE(link.Pop(0, out, valid, t));
  EXPECT_NEAR(out[0], 0.9 * 0.5 + 0.2, 1e-15);
  EXPECT_NEAR(out[1], 0.5, kExact);
  EXPECT_NEAR(out[2], -1.0, kExact);
  EXPECT_THROW(FaultyLink({.scales = {{"z", 2.0}}}, {"a"}, 4), tb::Error);
  EXPECT_THROW(FaultyLink({.scales = {{"a", std::nan("")}}}, {"a"}, 4), tb::Error);
}

TEST(FaultyLinkTest, NoiseHasItsStandardDeviation) {
  FaultyLink link({.noise_stddev = 0.01, .seed = 5}, {"a"}, 4);
  std::vector<double> out(1);
  std::vector<std::uint8_t> valid(1);
  std::int64_t t = 0;
  double sum = 0.0;
  double sum_sq = 0.0;
  const int kSamples = 20000;
  for (int k = 0; k < kSamples; ++k) {
    const double zero = 0.0;
    link.Push(k, std::span<const double>(&zero, 1));
    link.Pop(k, out, valid, t);
    sum += out[0];
    sum_sq += out[0] * out[0];
  }
  const double mean = sum / kSamples;
  EXPECT_NEAR(mean, 0.0, 3e-4);                                 // 3 sigma of the mean: 3 * 0.01 / sqrt(20000)
  EXPECT_NEAR(std::sqrt(sum_sq / kSamples - mean * mean), 0.01, 3e-4);
}

TEST(FaultyLinkTest, SameSeedSameBitsAndNoiseDoesNotShiftDropouts) {
  const FaultConfig config{.jitter_s = 0.02, .dropout_probability = 0.1, .noise_stddev = 0.0, .seed = 42};
  FaultConfig noisy = config;
  noisy.noise_stddev = 0.05;
  const Output a = RunLink(config, 500);
  const Output b = RunLink(config, 500);
  const Output c = RunLink(noisy, 500);
  EXPECT_EQ(a.sample_times, b.sample_times);
  for (std::size_t i = 0; i < a.first_values.size(); ++i) {
    if (!std::isnan(a.first_values[i])) {
      EXPECT_EQ(a.first_values[i], b.first_values[i]);
    }
  }
  EXPECT_EQ(a.sample_times, c.sample_times);  // the noise has a generator of its own
}

TEST(FaultyLinkTest, ConfigErrorsNameTheField) {
  EXPECT_THAT([] { FaultyLink({.delay_s = -1.0}, {"a"}, 4); },
              ThrowsMessage<Error>(HasSubstr("delay_s must be finite and >= 0, got -1")));
  EXPECT_THAT([] { FaultyLink({.dropout_probability = 1.5}, {"a"}, 4); },
              ThrowsMessage<Error>(HasSubstr("dropout_probability must be a probability in [0, 1], got 1.5")));
  EXPECT_THAT([] { FaultyLink({.burst_probability = 0.1}, {"a"}, 4); },
              ThrowsMessage<Error>(HasSubstr("burst_probability is set but burst_length is 0")));
  EXPECT_THAT([] { FaultyLink({.sign_flips = {"elbow"}}, {"a", "b"}, 4); },
              ThrowsMessage<Error>(HasSubstr("a sign flip names 'elbow', which is not a channel; the channels are [a, b]")));
}

}  // namespace
}  // namespace tb::loop
