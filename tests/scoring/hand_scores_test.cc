// scoring::ScoreHand (sim/scoring/hand_scores.h) on hand series with known answers: fingertip distances split into
// retargeting and tracking, the settle window and unsolved ticks left out, pinch success counted only while the
// human pinches.

#include "sim/scoring/hand_scores.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <stdexcept>

namespace tb::scoring {
namespace {

constexpr double kExact = 1e-12;  // mm: sums of a few exact binary fractions

// A thumb and an index finger over `ticks` ticks, every position 0 and every tick solved; the human apart.
HandSeries TwoFingers(std::size_t ticks) {
  HandSeries s;
  s.hand = "right";
  s.node = "leap";
  s.fingers = {"thumb", "index"};
  s.links = {"thumb_tip_head", "index_tip_head"};
  s.num_ticks = ticks;
  s.solved.assign(ticks, 1);
  s.target.assign(ticks * 2 * 3, 0.0);
  s.command_tips.assign(ticks * 2 * 3, 0.0);
  s.follower_tips.assign(ticks * 2 * 3, 0.0);
  s.human_pinch_m.assign(ticks * 2, 0.1);
  return s;
}

void SetPoint(std::vector<double>& series, std::size_t tick, std::size_t finger, std::array<double, 3> p) {
  for (std::size_t c = 0; c < 3; ++c) series[(tick * 2 + finger) * 3 + c] = p[c];
}

TEST(HandScoresTest, FingertipErrorSplitsIntoRetargetingAndTracking) {
  HandSeries s = TwoFingers(2);
  // Index: the optimiser reached 3 mm short of the target along x, the follower another 4 mm along y.
  for (std::size_t k = 0; k < 2; ++k) {
    SetPoint(s.target, k, 1, {0.003, 0.0, 0.0});
    SetPoint(s.follower_tips, k, 1, {0.0, 0.004, 0.0});
  }
  const HandScores scores = ScoreHand(s, 0);
  ASSERT_EQ(scores.fingertips.size(), 2u);
  const FingertipScores& index = scores.fingertips[1];
  EXPECT_EQ(index.finger, "index");
  EXPECT_EQ(index.link, "index_tip_head");
  EXPECT_NEAR(index.command_vs_target_mm.rmse, 3.0, kExact);
  EXPECT_NEAR(index.follower_vs_command_mm.rmse, 4.0, kExact);
  EXPECT_NEAR(index.follower_vs_target_mm.rmse, 5.0, kExact);  // the 3-4-5 triangle: both effects together
  EXPECT_EQ(index.follower_vs_target_mm.num_samples, 2u);
  EXPECT_NEAR(scores.fingertips[0].follower_vs_target_mm.max_abs, 0.0, kExact);
  ASSERT_TRUE(scores.all_fingertips_mm.has_value());
  EXPECT_EQ(scores.all_fingertips_mm->num_samples, 4u);
  EXPECT_NEAR(scores.all_fingertips_mm->max_abs, 5.0, kExact);
}

TEST(HandScoresTest, TheSettleWindowAndUnsolvedTicksAreLeftOut) {
  HandSeries s = TwoFingers(4);
  SetPoint(s.follower_tips, 0, 0, {1.0, 0.0, 0.0});  // before the settle window
  SetPoint(s.follower_tips, 2, 0, {1.0, 0.0, 0.0});  // unsolved: no target that tick
  s.solved[2] = 0;
  const HandScores scores = ScoreHand(s, 1);
  EXPECT_EQ(scores.scored_ticks, 2u);
  EXPECT_EQ(scores.unsolved_ticks, 1u);
  EXPECT_NEAR(scores.fingertips[0].follower_vs_target_mm.max_abs, 0.0, kExact);
}

TEST(HandScoresTest, NoSolvedTickLeavesNoFingertipScoreToPassACriterion) {
  HandSeries s = TwoFingers(3);
  s.solved.assign(3, 0);
  const HandScores scores = ScoreHand(s, 0);
  EXPECT_EQ(scores.unsolved_ticks, 3u);
  EXPECT_TRUE(scores.fingertips.empty());
  EXPECT_FALSE(scores.all_fingertips_mm.has_value());
  EXPECT_TRUE(scores.pinches.empty());
}

TEST(HandScoresTest, PinchSuccessCountsOnlyTheHumansPinchTicks) {
  const PinchThresholds thresholds{.human_m = 0.02, .follower_m = 0.03};
  HandSeries s = TwoFingers(4);
  // Ticks 1-3: the human pinches (1 cm). The follower's tips: 40 mm apart at tick 1, 20 and 10 mm at ticks 2, 3;
  // at tick 0 (the human apart) they touch, which is no pinch success: the human did not ask for one.
  const std::array<double, 4> follower_gap = {0.0, 0.04, 0.02, 0.01};
  for (std::size_t k = 0; k < 4; ++k) {
    if (k > 0) s.human_pinch_m[k * 2 + 1] = 0.01;
    SetPoint(s.follower_tips, k, 1, {follower_gap[k], 0.0, 0.0});
  }
  const HandScores scores = ScoreHand(s, 0, thresholds);
  ASSERT_EQ(scores.pinches.size(), 1u);
  const PinchScores& pinch = scores.pinches[0];
  EXPECT_EQ(pinch.finger, "index");
  EXPECT_EQ(pinch.human_ticks, 3u);
  EXPECT_EQ(pinch.follower_ticks, 2u);
  ASSERT_TRUE(pinch.success_rate.has_value());
  EXPECT_NEAR(*pinch.success_rate, 2.0 / 3.0, kExact);
  EXPECT_NEAR(*pinch.follower_median_mm, 20.0, kExact);
  EXPECT_NEAR(*pinch.follower_max_mm, 40.0, kExact);
}

TEST(HandScoresTest, NoHumanPinchHasNoSuccessRate) {
  const HandScores scores = ScoreHand(TwoFingers(3), 0);
  ASSERT_EQ(scores.pinches.size(), 1u);
  EXPECT_EQ(scores.pinches[0].human_ticks, 0u);
  EXPECT_FALSE(scores.pinches[0].success_rate.has_value());
}

TEST(HandScoresTest, WithoutAThumbNothingIsAPinch) {
  HandSeries s = TwoFingers(2);
  s.fingers = {"index", "middle"};
  EXPECT_TRUE(ScoreHand(s, 0).pinches.empty());
}

TEST(HandScoresTest, OnlyTheFirstNumTicksAreRead) {
  // The closed loop's series are sized for its capacity: ticks after num_ticks hold whatever, and are not scored.
  HandSeries s = TwoFingers(2);
  SetPoint(s.follower_tips, 1, 1, {0.0, 0.004, 0.0});
  const HandScores exact = ScoreHand(s, 0);
  HandSeries longer = TwoFingers(3);
  longer.num_ticks = 2;
  SetPoint(longer.follower_tips, 1, 1, {0.0, 0.004, 0.0});
  SetPoint(longer.follower_tips, 2, 1, {1.0, 0.0, 0.0});  // after the run: would be a 1 m error
  longer.human_pinch_m[2 * 2 + 1] = 0.0;                  // and a pinch
  const HandScores scores = ScoreHand(longer, 0);
  EXPECT_EQ(scores.scored_ticks, 2u);
  ASSERT_EQ(scores.fingertips.size(), 2u);
  EXPECT_EQ(scores.fingertips[1].follower_vs_target_mm.num_samples, 2u);
  EXPECT_EQ(scores.fingertips[1].follower_vs_target_mm.max_abs, exact.fingertips[1].follower_vs_target_mm.max_abs);
  EXPECT_EQ(scores.fingertips[1].follower_vs_target_mm.rmse, exact.fingertips[1].follower_vs_target_mm.rmse);
  ASSERT_EQ(scores.pinches.size(), 1u);
  EXPECT_EQ(scores.pinches[0].human_ticks, 0u);
}

TEST(HandScoresErrorTest, SeriesOfTheWrongLengthAreNamed) {
  HandSeries s = TwoFingers(3);
  s.target.pop_back();  // one value short of 3 ticks
  EXPECT_THAT([&] { ScoreHand(s, 0); },
              ::testing::ThrowsMessage<std::exception>(::testing::HasSubstr(
                  "scoring::ScoreHand(): hand 'right': series 'target' holds 17 values; 3 ticks of 2 fingers need "
                  "18")));
  HandSeries unsolved = TwoFingers(3);
  unsolved.solved.pop_back();
  EXPECT_THAT([&] { ScoreHand(unsolved, 0); },
              ::testing::ThrowsMessage<std::exception>(::testing::HasSubstr(
                  "series 'solved' holds 2 values; 3 ticks of 2 fingers need 3")));
  HandSeries nan = TwoFingers(2);
  nan.human_pinch_m[1] = NAN;
  EXPECT_THAT([&] { ScoreHand(nan, 0); },
              ::testing::ThrowsMessage<std::exception>(::testing::HasSubstr(
                  "the human's pinch distance of 'index' is not finite at tick 0")));
}

}  // namespace
}  // namespace tb::scoring
