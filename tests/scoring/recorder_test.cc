// The Recorder end to end on a synthetic run with known answers: a constant offset, a pure delay, a wrapping wrist,
// a gripper kept out of the aggregate, end-effector poses, and the Record() error paths.

#include "sim/scoring/recorder.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

#include <Eigen/Geometry>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"

namespace tb::scoring {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

constexpr double kPi = std::numbers::pi;
constexpr double kPeriodS = 0.01;
constexpr std::int64_t kPeriodNs = 10'000'000;
constexpr int kTicks = 1000;
constexpr double kTol = 1e-9;

RecorderConfig ThreeJoints() {
  return {.joints = {{.name = "shoulder_pan"}, {.name = "wrist_roll"}, {.name = "gripper", .is_angle = false,
                                                                        .in_aggregate = false}},
          .capacity_ticks = kTicks,
          .nominal_period_s = kPeriodS};
}

double Command(int joint, double t) {
  if (joint == 1) return WrapAngle(kPi + 0.4 * std::sin(2.0 * kPi * 0.25 * t));  // crosses +-pi all the time
  return 0.5 * std::sin(2.0 * kPi * 0.2 * t + joint);
}

TEST(RecorderTest, ConstantOffsetAndWrappingWrist) {
  constexpr double kOffset = 0.02;
  RecorderConfig config = ThreeJoints();
  config.record_leader = true;
  Recorder recorder(config);
  for (int k = 0; k < kTicks; ++k) {
    const double t = k * kPeriodS;
    std::array<double, 3> command{};
    std::array<double, 3> follower{};
    std::array<double, 3> leader{};
    for (int j = 0; j < 3; ++j) {
      command[j] = Command(j, t);
      // Wrapping the follower too puts the wrist's raw difference near 2*pi whenever the two straddle +-pi.
      follower[j] = j == 1 ? WrapAngle(command[j] - kOffset) : command[j] - kOffset;
      leader[j] = command[j] + kOffset;
    }
    recorder.Record({.t_ns = k * kPeriodNs, .command = command, .follower = follower, .leader = leader});
  }
  const RunScores scores = recorder.Compute();
  EXPECT_EQ(scores.num_ticks, static_cast<std::size_t>(kTicks));
  EXPECT_NEAR(scores.duration_s, (kTicks - 1) * kPeriodS, kTol);
  ASSERT_EQ(scores.joints.size(), 3u);
  for (const JointScores& joint : scores.joints) {
    SCOPED_TRACE(joint.name);
    EXPECT_NEAR(joint.command_vs_follower.error.rmse, kOffset, kTol);
    EXPECT_NEAR(joint.command_vs_follower.error.max_abs, kOffset, kTol);
    EXPECT_NEAR(joint.command_vs_follower.error.p95_abs, kOffset, kTol);
    ASSERT_TRUE(joint.leader_vs_follower.has_value());
    EXPECT_NEAR(joint.leader_vs_follower->error.mae, 2.0 * kOffset, kTol);
    EXPECT_EQ(joint.command_jumps, 0);
    EXPECT_EQ(joint.stalls.count, 0);
  }
  EXPECT_NEAR(scores.aggregate_command_vs_follower.error.rmse, kOffset, kTol);
  EXPECT_EQ(scores.aggregate_command_vs_follower.error.num_samples, 2u * kTicks);  // the gripper is left out
  EXPECT_NEAR(scores.cadence.achieved_hz, 100.0, 1e-9);
  EXPECT_FALSE(scores.ee.has_value());
}

TEST(RecorderTest, PureDelayIsEstimatedAndCompensated) {
  constexpr double kDelayS = 0.12;
  Recorder recorder({.joints = {{.name = "a"}, {.name = "b"}}, .capacity_ticks = kTicks, .nominal_period_s = kPeriodS});
  for (int k = 0; k < kTicks; ++k) {
    const double t = k * kPeriodS;
    const std::array<double, 2> command = {Command(0, t), Command(2, t)};
    const std::array<double, 2> follower = {Command(0, t - kDelayS), Command(2, t - kDelayS)};
    recorder.Record({.t_ns = k * kPeriodNs, .command = command, .follower = follower});
  }
  const RunScores scores = recorder.Compute();
  for (const JointScores& joint : scores.joints) {
    SCOPED_TRACE(joint.name);
    ASSERT_TRUE(joint.command_vs_follower.lag.lag_s.has_value());
    EXPECT_NEAR(*joint.command_vs_follower.lag.lag_s, kDelayS, kPeriodS);
    EXPECT_GT(joint.command_vs_follower.error.rmse, 0.05);
    EXPECT_LT(joint.command_vs_follower.lag_compensated_rmse, 1e-3);
    EXPECT_FALSE(joint.leader_vs_follower.has_value());
  }
  const TrackingScores& aggregate = scores.aggregate_command_vs_follower;
  ASSERT_TRUE(aggregate.lag.lag_s.has_value());
  EXPECT_NEAR(*aggregate.lag.lag_s, kDelayS, kPeriodS);
  EXPECT_LT(aggregate.lag_compensated_rmse, 1e-3);
}

TEST(RecorderTest, StillRunHasNoLagEstimate) {
  Recorder recorder({.joints = {{.name = "a"}}, .capacity_ticks = kTicks, .nominal_period_s = kPeriodS});
  const std::array<double, 1> still = {0.25};
  for (int k = 0; k < kTicks; ++k) recorder.Record({.t_ns = k * kPeriodNs, .command = still, .follower = still});
  const RunScores scores = recorder.Compute();
  EXPECT_EQ(scores.joints[0].command_vs_follower.lag.status, LagStatus::kStillSignal);
  EXPECT_FALSE(scores.joints[0].command_vs_follower.lag.lag_s.has_value());
  EXPECT_EQ(scores.joints[0].command_vs_follower.lag_compensated_rmse, 0.0);
  EXPECT_FALSE(scores.joints[0].command_ldj.has_value());
}

TEST(RecorderTest, EndEffectorPoses) {
  Recorder recorder(ThreeJoints());
  const std::array<double, 3> q = {0.1, 0.2, 0.3};
  const Eigen::Quaterniond tilt(Eigen::AngleAxisd(3.0 * kPi / 180.0, Eigen::Vector3d::UnitY()));
  std::vector<Pose> target, achieved, unclamped;
  for (int k = 0; k < 200; ++k) {
    const double x = 0.2 + 0.05 * std::sin(0.02 * k);
    target.push_back({x, 0.0, 0.1, 0.0, 0.0, 0.0, 1.0});
    achieved.push_back({x, 0.004, 0.1, tilt.x(), tilt.y(), tilt.z(), tilt.w()});
    unclamped.push_back({x, 0.0, 0.1 + 0.01, 0.0, 0.0, 0.0, 1.0});  // 10 mm above target
    recorder.Record({.t_ns = k * kPeriodNs, .command = q, .follower = q});
  }
  EXPECT_FALSE(recorder.Compute().ee.has_value()) << "no poses set yet";
  recorder.SetEePoses(target, achieved, unclamped);
  const RunScores scores = recorder.Compute();
  ASSERT_TRUE(scores.ee.has_value());
  EXPECT_NEAR(scores.ee->error.position_mm.rmse, 4.0, kTol);
  EXPECT_NEAR(scores.ee->error.orientation_deg.max_abs, 3.0, kTol);
  ASSERT_TRUE(scores.ee->target_ldj.has_value());
  ASSERT_TRUE(scores.ee_vs_unclamped_target.has_value());
  // sqrt(4^2 + 10^2) mm from the unclamped target.
  EXPECT_NEAR(scores.ee_vs_unclamped_target->error.position_mm.rmse, std::sqrt(116.0), kTol);
  ASSERT_EQ(recorder.ee_target().size(), 200u);
  EXPECT_EQ(recorder.ee_achieved()[5][1], 0.004);
}

TEST(RecorderTest, SetEePosesRejectsAWrongLengthOrNonFinitePose) {
  Recorder recorder(ThreeJoints());
  const std::array<double, 3> q = {0.1, 0.2, 0.3};
  for (int k = 0; k < 3; ++k) recorder.Record({.t_ns = k * kPeriodNs, .command = q, .follower = q});
  const std::vector<Pose> three(3, Pose{0, 0, 0, 0, 0, 0, 1});
  EXPECT_THAT([&] { recorder.SetEePoses(three, std::vector<Pose>(2)); },
              ThrowsMessage<Error>(HasSubstr("achieved has 2 poses; expected one per recorded tick (3)")));
  std::vector<Pose> bad = three;
  bad[1][2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT([&] { recorder.SetEePoses(bad, three); },
              ThrowsMessage<Error>(HasSubstr("target at tick 1 has a non-finite value")));
}

// The settle window: scoring from S equals scoring a recorder that only holds the ticks from S on.
TEST(RecorderTest, ScoreFromEqualsScoringTheCutSeries) {
  constexpr int kTicksHere = 300;
  constexpr double kFromS = 0.75;  // 75 ticks of 10 ms: the cut is at tick 75
  constexpr int kFirst = 75;
  RecorderConfig config = ThreeJoints();
  config.record_leader = true;
  Recorder whole(config);
  config.capacity_ticks = kTicksHere - kFirst;
  Recorder cut(config);
  std::array<double, 3> command{}, follower{}, leader{};
  for (int k = 0; k < kTicksHere; ++k) {
    const double t = k * kPeriodS;
    for (std::size_t j = 0; j < 3; ++j) {
      // A large start transient, then tracking with a small delay.
      command[j] = 0.3 * std::sin(2.0 * kPi * 0.7 * t + static_cast<double>(j));
      follower[j] = 0.3 * std::sin(2.0 * kPi * 0.7 * (t - 0.02) + static_cast<double>(j)) + (k < 50 ? 0.5 : 0.0);
      leader[j] = command[j] + 0.001;
    }
    const TickRecord tick{.t_ns = k * kPeriodNs, .command = command, .follower = follower, .leader = leader};
    whole.Record(tick);
    if (k >= kFirst) cut.Record(tick);
  }
  const RunScores from = whole.Compute(kFromS);
  const RunScores reference = cut.Compute();
  EXPECT_EQ(from.first_scored_tick, static_cast<std::size_t>(kFirst));
  EXPECT_EQ(from.score_from_s, kFromS);
  EXPECT_EQ(from.num_ticks, reference.num_ticks);
  EXPECT_EQ(from.duration_s, reference.duration_s);
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_EQ(from.joints[j].command_vs_follower.error.rmse, reference.joints[j].command_vs_follower.error.rmse);
    EXPECT_EQ(from.joints[j].command_vs_follower.error.max_abs, reference.joints[j].command_vs_follower.error.max_abs);
    EXPECT_EQ(from.joints[j].command_vs_follower.lag.lag_s, reference.joints[j].command_vs_follower.lag.lag_s);
    EXPECT_EQ(from.joints[j].leader_vs_follower->error.p95_abs, reference.joints[j].leader_vs_follower->error.p95_abs);
    EXPECT_EQ(from.joints[j].follower_ldj, reference.joints[j].follower_ldj);
  }
  EXPECT_EQ(from.aggregate_command_vs_follower.error.rmse, reference.aggregate_command_vs_follower.error.rmse);
  // The transient is gone from the scores: the whole run's max error holds it.
  EXPECT_GT(whole.Compute().aggregate_command_vs_follower.error.max_abs, 0.4);
  EXPECT_LT(from.aggregate_command_vs_follower.error.max_abs, 0.1);
  EXPECT_THAT([&] { (void)whole.Compute(2.99); },
              ThrowsMessage<Error>(HasSubstr("1 ticks left to score (300 recorded, score_from_s = 2.99 s)")));
  EXPECT_THAT([&] { (void)whole.Compute(-1.0); }, ThrowsMessage<Error>(HasSubstr("score_from_s is -1")));
}

TEST(RecorderTest, AJointWithAnOmittedLeaderHasNoLeaderScoreAndSaysWhy) {
  RecorderConfig config = ThreeJoints();
  config.record_leader = true;
  config.joints[1].leader_omitted = "no map into the follower's units";
  Recorder recorder(config);
  std::array<double, 3> q{};
  for (int k = 0; k < 100; ++k) {
    q = {0.01 * k, 0.02 * k, 0.03 * k};
    recorder.Record({.t_ns = k * kPeriodNs, .command = q, .follower = q, .leader = q});
  }
  const RunScores scores = recorder.Compute();
  EXPECT_TRUE(scores.joints[0].leader_vs_follower.has_value());
  EXPECT_FALSE(scores.joints[1].leader_vs_follower.has_value());
  EXPECT_EQ(scores.joints[1].leader_omitted, "no map into the follower's units");
  EXPECT_TRUE(scores.joints[2].leader_omitted.empty());
  // The aggregate pools the in_aggregate joints that are scored: joint 0 alone (joint 2 is not in the aggregate).
  EXPECT_EQ(scores.aggregate_leader_vs_follower->error.num_samples, 100u);
}

TEST(RecorderTest, AccessorsExposeTheRecordedSeries) {
  Recorder recorder({.joints = {{.name = "a"}, {.name = "b"}}, .capacity_ticks = 4, .nominal_period_s = kPeriodS});
  const std::array<double, 2> command = {1.0, 2.0};
  const std::array<double, 2> follower = {3.0, 4.0};
  recorder.Record({.t_ns = 5, .command = command, .follower = follower});
  recorder.Record({.t_ns = 7, .command = follower, .follower = command});
  EXPECT_EQ(recorder.num_ticks(), 2u);
  EXPECT_EQ(recorder.capacity(), 4u);
  EXPECT_THAT(recorder.time_ns(), ::testing::ElementsAre(5, 7));
  EXPECT_EQ(recorder.command()(1, 0), 3.0);
  EXPECT_EQ(recorder.follower()(0, 1), 4.0);
  EXPECT_EQ(recorder.leader().rows(), 0);
  recorder.Clear();
  EXPECT_EQ(recorder.num_ticks(), 0u);
}

TEST(RecorderTest, RejectsBadConfig) {
  EXPECT_THAT([] { Recorder({.capacity_ticks = 10, .nominal_period_s = kPeriodS}); },
              ThrowsMessage<Error>(HasSubstr("Recorder(): no joints configured")));
  EXPECT_THAT([] { Recorder({.joints = {{.name = "a"}, {.name = "a"}}, .capacity_ticks = 10, .nominal_period_s = 0.01}); },
              ThrowsMessage<Error>(HasSubstr("Recorder(): joint 'a' is configured twice")));
  EXPECT_THAT([] { Recorder({.joints = {{.name = "a"}}, .capacity_ticks = 0, .nominal_period_s = kPeriodS}); },
              ThrowsMessage<Error>(HasSubstr("capacity_ticks is 0")));
  EXPECT_THAT([] { Recorder({.joints = {{.name = "a"}}, .capacity_ticks = 10}); },
              ThrowsMessage<Error>(HasSubstr("nominal_period_s is 0")));
}

TEST(RecorderTest, RejectsBadTicks) {
  Recorder recorder(ThreeJoints());
  const std::array<double, 3> three = {0.0, 0.0, 0.0};
  const std::array<double, 2> two = {0.0, 0.0};
  const std::array<double, 3> with_nan = {0.0, std::numeric_limits<double>::quiet_NaN(), 0.0};
  EXPECT_THAT([&] { recorder.Record({.t_ns = 0, .command = two, .follower = three}); },
              ThrowsMessage<Error>(HasSubstr("Recorder::Record(): tick 0: command has 2 values, expected 3")));
  EXPECT_THAT([&] { recorder.Record({.t_ns = 0, .command = three, .follower = with_nan}); },
              ThrowsMessage<Error>(HasSubstr("tick 0: follower wrist_roll [1] is nan; samples must be finite")));
  EXPECT_THAT([&] { recorder.Record({.t_ns = 0, .command = three, .follower = three, .leader = three}); },
              ThrowsMessage<Error>(HasSubstr("leader has 3 values, expected 0 (it is not recorded")));
  EXPECT_THAT([&] { recorder.Compute(); },
              ThrowsMessage<Error>(HasSubstr("Recorder::Compute(): 0 ticks left to score (0 recorded, score_from_s = 0 s); expected at least 2")));
  recorder.Record({.t_ns = 100, .command = three, .follower = three});
  EXPECT_THAT([&] { recorder.Record({.t_ns = 100, .command = three, .follower = three}); },
              ThrowsMessage<Error>(HasSubstr("tick 1: t_ns = 100 is not after the previous tick's 100")));

  Recorder tiny({.joints = {{.name = "a"}}, .capacity_ticks = 1, .nominal_period_s = kPeriodS});
  const std::array<double, 1> one = {0.0};
  tiny.Record({.t_ns = 0, .command = one, .follower = one});
  EXPECT_THAT([&] { tiny.Record({.t_ns = 1, .command = one, .follower = one}); },
              ThrowsMessage<Error>(HasSubstr("the recorder is full (capacity_ticks = 1)")));
}

}  // namespace
}  // namespace tb::scoring
