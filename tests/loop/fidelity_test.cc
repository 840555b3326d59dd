// The numbers of a run mean what they name: the default job (the real SO-101 recordings, kp998_kv, the joint mirror)
// scores tracking; the follower starts at the leader without a jump; limit excess is counted per joint exactly as
// the trace and the scene's ranges say; the gripper's leader score is in radians; the synthetic leaders never touch
// the table; the end-effector target is what the follower was asked to do; lag is measured even when shorter than a
// tick; actions wait for the leader.
//
// Thresholds are measurements of this loop (Release, MuJoCo 2.2.2) times a stated margin.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "devices/profile_leader.h"
#include "devices/replay/csv_trace.h"
#include "devices/replay/trace_replay.h"
#include "retarget/core/error.h"
#include "retarget/pipeline/pipeline_file.h"
#include "sim/loop/closed_loop.h"
#include "sim/mujoco/actuators.h"
#include "sim/mujoco/model.h"
#include "tests/support/repo.h"

namespace tb::loop {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

using tb::testing::Repo;
const std::string kScene(tb::testing::kSo101Scene);
const std::string kJointPipeline(tb::testing::kSo101JointPipeline);
const std::string kTaskPipeline(tb::testing::kSo101TaskPipeline);
constexpr double kControlPeriodS = 0.01;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// The pipeline's gripper map (so101_follower_joint.yaml): the leader's gripper radians -> the follower's.
constexpr double kGripperScale = -1.2515561;
constexpr double kGripperOffset = 1.6531766;

struct Recording {
  std::string path;
  double duration_s;
  // Arm RMSE bound: measured aggregate command -> follower RMSE with kp998_kv and a matched start, times about 2
  // (another compiler or libm may move the servo's sub-mrad details, not the tracking).
  double arm_rmse_bound;
  double ee_rmse_bound_mm;  // measured end-effector RMSE (target at the clamped command), times about 2
};

// bipu "startled": measured 2.17 mrad arm RMSE, 0.66 mm EE (10 s). ahe: 3.09 mrad, 1.31 mm (5.9 s).
const Recording kBipu{"recordings/so101_bipu_startled.csv", 10.0, 4.5e-3, 1.5};
const Recording kAhe{"recordings/so101_cute_tapochek_ahe.csv", 5.9, 6.0e-3, 2.6};

struct RunResult {
  ClosedLoopStats stats;
  scoring::RunScores scores;
  std::vector<std::string> joints;
  std::vector<std::int64_t> t_ns;
  Eigen::MatrixXd command, follower, leader;
};

RunResult RunLoop(devices::LeaderDevice& device, ClosedLoopConfig config, const std::string& pipeline = kJointPipeline,
            const std::string& preset = "kp998_kv") {
  const sim::Model model = sim::Model::FromFile(Repo(kScene), {.gain_preset = preset});
  retarget::Graph graph = pipeline::LoadPipelineFile(Repo(pipeline));
  ClosedLoop loop(config, device, graph, model);
  loop.Run();
  const scoring::RunScores scores = loop.ComputeScores();
  const scoring::Recorder& recorder = loop.recorder();
  return RunResult{loop.stats(), scores, loop.scored_joints(),
             std::vector<std::int64_t>(recorder.time_ns().begin(), recorder.time_ns().end()), recorder.command(),
             recorder.follower(), recorder.leader()};
}

devices::JointTrace LoadRecording(const Recording& recording) {
  return devices::LoadCsvTrace(Repo(recording.path));  // as `teleopbench run` reads them: radians
}

RunResult RunRecording(const Recording& recording, ClosedLoopConfig config = {}) {
  devices::TraceReplay replay(LoadRecording(recording));
  config.duration_s = recording.duration_s;
  return RunLoop(replay, config);
}

std::size_t Index(const std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  EXPECT_NE(it, names.end()) << name;
  return static_cast<std::size_t>(it - names.begin());
}

// --- The default job -------------------------------------------------------------------------------------------

class DefaultJobTest : public ::testing::TestWithParam<Recording> {};

TEST_P(DefaultJobTest, ScoresDescribeTracking) {
  const RunResult run = RunRecording(GetParam());
  EXPECT_EQ(run.stats.placed_at_tick, 0);
  EXPECT_LT(run.scores.aggregate_command_vs_follower.error.rmse, GetParam().arm_rmse_bound);
  ASSERT_TRUE(run.scores.ee.has_value());
  EXPECT_LT(run.scores.ee->error.position_mm.rmse, GetParam().ee_rmse_bound_mm);
  EXPECT_EQ(run.stats.world_contact_ticks, 0);
  // The aggregate lag is measured (a fast servo: under a tick), not an edge or a still signal.
  const scoring::LagEstimate& lag = run.scores.aggregate_command_vs_follower.lag;
  ASSERT_EQ(lag.status, scoring::LagStatus::kOk) << scoring::LagStatusName(lag.status);
  EXPECT_LT(std::abs(*lag.lag_s), kControlPeriodS);
}

// The per-joint limit report equals what the trace and the scene's ranges say: at tick k the action holds the
// newest trace sample due by k * period (identity map on the arm), and it is beyond range when outside the
// actuator's ctrlrange.
TEST_P(DefaultJobTest, LimitExcessPerJointMatchesTheTrace) {
  const RunResult run = RunRecording(GetParam());
  const devices::JointTrace trace = LoadRecording(GetParam());
  const sim::Model model = sim::Model::FromFile(Repo(kScene));
  const sim::ActuatorMap actuators(model);
  const std::int64_t t0 = trace.frames.front().sample_time_ns;
  for (std::size_t j = 0; j < run.joints.size(); ++j) {
    const std::string& joint = run.joints[j];
    const sim::JointActuator& actuator = actuators.Get(joint);
    std::int64_t beyond = 0;
    double max_excess = 0.0;
    std::size_t sample = 0;
    for (const std::int64_t t : run.t_ns) {
      while (sample + 1 < trace.frames.size() && trace.frames[sample + 1].sample_time_ns - t0 <= t) ++sample;
      double value = trace.frames[sample].Find(joint)->position;
      if (joint == "gripper") value = kGripperOffset + kGripperScale * value;
      const double excess = std::max(value - actuator.ctrl_upper, actuator.ctrl_lower - value);
      if (excess > 0.0) {
        ++beyond;
        max_excess = std::max(max_excess, excess);
      }
    }
    SCOPED_TRACE(joint);
    const JointLimitStats& limit = run.stats.limits[j];
    EXPECT_EQ(limit.joint, joint);
    EXPECT_EQ(limit.ticks_beyond, beyond);
    // The action passes through float32 (the TensorReorderer's dtype): 1e-6 rad covers its rounding.
    EXPECT_NEAR(limit.max_excess_rad, max_excess, 1e-6);
  }
}

INSTANTIATE_TEST_SUITE_P(Recordings, DefaultJobTest, ::testing::Values(kBipu, kAhe),
                         [](const ::testing::TestParamInfo<Recording>& param) {
                           return param.param.path.find("bipu") != std::string::npos ? "bipu" : "ahe";
                         });

// bipu's leader goes past wrist_flex and shoulder_lift (measured 853 and 170 ticks, 5.24 and 2.86 degrees): the test
// above would pass vacuously if nothing were beyond range.
TEST(FidelityTest, BipuGoesBeyondTheFollowersRange) {
  const RunResult run = RunRecording(kBipu);
  EXPECT_GT(run.stats.limits[Index(run.joints, "wrist_flex")].ticks_beyond, 800);
  EXPECT_GT(run.stats.limits[Index(run.joints, "wrist_flex")].max_excess_rad * kRadToDeg, 5.0);
  EXPECT_GT(run.stats.limits[Index(run.joints, "shoulder_lift")].ticks_beyond, 150);
}

// --- The start pose --------------------------------------------------------------------------------------------

// The most the kp998_kv servo moves in one 10 ms tick from rest under full torque is far below this: the first tick
// must not jump. Measured: 0.3 mrad (gravity settling on the placed pose).
constexpr double kNoStartJumpRad = 5e-3;

TEST(FidelityTest, LeaderStartPlacesTheFollowerWithoutAJump) {
  const RunResult run = RunRecording(kBipu);
  const devices::JointTrace trace = LoadRecording(kBipu);
  const sim::Model model = sim::Model::FromFile(Repo(kScene));
  const sim::ActuatorMap actuators(model);
  for (std::size_t j = 0; j < run.joints.size(); ++j) {
    SCOPED_TRACE(run.joints[j]);
    const sim::JointActuator& actuator = actuators.Get(run.joints[j]);
    double first = trace.frames.front().Find(run.joints[j])->position;
    if (run.joints[j] == "gripper") first = kGripperOffset + kGripperScale * first;
    const double placed = std::clamp(first, actuator.joint_lower, actuator.joint_upper);
    EXPECT_NEAR(run.follower(0, static_cast<Eigen::Index>(j)), placed, kNoStartJumpRad);
  }
}

// Started at q = 0 instead, the follower must travel to the leader (pan 0.74, wrist_flex 1.22 rad): the start
// transient is what the settle window is for. Measured max command -> follower error 1.21 rad unscored, and the
// scores from 1 s on as low as the matched start's.
TEST(FidelityTest, ZeroStartIsATransientTheSettleWindowRemoves) {
  ClosedLoopConfig config;
  config.initial_pose = "zero";
  const RunResult whole = RunRecording(kBipu, config);
  EXPECT_EQ(whole.stats.placed_at_tick, -1);
  EXPECT_GT(whole.scores.aggregate_command_vs_follower.error.max_abs, 1.0);
  config.score_from_s = 1.0;
  const RunResult settled = RunRecording(kBipu, config);
  EXPECT_EQ(settled.scores.first_scored_tick, 100u);
  EXPECT_LT(settled.scores.aggregate_command_vs_follower.error.rmse, kBipu.arm_rmse_bound);
}

TEST(FidelityTest, KeyframeStartUsesTheKeyframe) {
  ClosedLoopConfig config;
  config.initial_pose = "rest";
  config.duration_s = 0.2;
  devices::ProfileLeader leader(devices::ProfileLeaderConfig{.profile = devices::LeaderProfile::kStep,
                                                             .step_time_s = 1.0});  // holds 0 during the run
  const RunResult run = RunLoop(leader, config);
  const sim::Model model = sim::Model::FromFile(Repo(kScene));
  // At tick 0 the follower is still near rest (it has just been told to go to the leader's 0).
  EXPECT_NEAR(run.follower(0, static_cast<Eigen::Index>(Index(run.joints, "shoulder_lift"))),
              *model.KeyframeJointPosition("rest", "shoulder_lift"), 0.05);
}

TEST(FidelityTest, UnknownInitialPoseListsTheChoices) {
  const sim::Model model = sim::Model::FromFile(Repo(kScene));
  retarget::Graph graph = pipeline::LoadPipelineFile(Repo(kJointPipeline));
  devices::ProfileLeader leader(devices::ProfileLeaderConfig{});
  ClosedLoopConfig config;
  config.initial_pose = "sofa";
  EXPECT_THAT([&] { ClosedLoop loop(config, leader, graph, model); },
              ThrowsMessage<tb::Error>(HasSubstr("initial pose 'sofa' is not one of [leader, zero, home, rest]")));
}

// Task mode starts at the IK solution of the first command: the first tick's end-effector error is the tracking
// error of a still arm, not a journey from q = 0. Measured 0.01 mm.
TEST(FidelityTest, TaskModeStartsAtTheFirstCommandsIkSolution) {
  devices::TraceReplay replay(LoadRecording(kAhe));
  ClosedLoopConfig config;
  config.duration_s = 1.0;
  config.action_mode = ActionMode::kTask;
  const sim::Model model = sim::Model::FromFile(Repo(kScene));
  retarget::Graph graph = pipeline::LoadPipelineFile(Repo(kTaskPipeline));
  ClosedLoop loop(config, replay, graph, model);
  loop.Run();
  (void)loop.ComputeScores();
  EXPECT_EQ(loop.stats().placed_at_tick, 0);
  const auto& target = loop.recorder().ee_target();
  const auto& achieved = loop.recorder().ee_achieved();
  EXPECT_LT(scoring::PositionErrorMm(target[0], achieved[0]), 1.0);
}

// --- The gripper, the end effector, the waiting --------------------------------------------------------------------

// The gripper's leader is its radians mapped through the pipeline's own affine: the leader -> follower score is
// radians against radians (measured 0.48 mrad on bipu), not a fraction against radians (172 mrad before).
constexpr double kGripperLeaderRmseBound = 5e-3;

TEST(FidelityTest, GripperLeaderIsInTheFollowersUnits) {
  const RunResult run = RunRecording(kBipu);
  const std::size_t gripper = Index(run.joints, "gripper");
  const devices::JointTrace trace = LoadRecording(kBipu);
  EXPECT_DOUBLE_EQ(run.leader(0, static_cast<Eigen::Index>(gripper)),
                   kGripperOffset + kGripperScale * trace.frames.front().Find("gripper")->position);
  ASSERT_TRUE(run.scores.joints[gripper].leader_vs_follower.has_value());
  EXPECT_LT(run.scores.joints[gripper].leader_vs_follower->error.rmse, kGripperLeaderRmseBound);
}

TEST(FidelityTest, TaskModeSaysWhyTheGripperHasNoLeaderScore) {
  devices::TraceReplay replay(LoadRecording(kAhe));
  ClosedLoopConfig config;
  config.duration_s = 1.0;
  config.action_mode = ActionMode::kTask;
  const RunResult run = RunLoop(replay, config, kTaskPipeline);
  const std::size_t gripper = Index(run.joints, "gripper");
  EXPECT_FALSE(run.scores.joints[gripper].leader_vs_follower.has_value());
  EXPECT_THAT(run.scores.joints[gripper].leader_omitted, HasSubstr("not a leader joint"));
  EXPECT_TRUE(run.scores.joints[Index(run.joints, "elbow_flex")].leader_vs_follower.has_value());
}

// In joint mode the target is the site at the clamped command, what the follower was asked to do (measured 0.66 mm
// on bipu); the leader's unclamped pose is reported beside it (measured 13.3 mm: the leader beyond wrist_flex's
// range for 853 ticks).
TEST(FidelityTest, EndEffectorTargetIsTheClampedCommand) {
  const RunResult run = RunRecording(kBipu);
  ASSERT_TRUE(run.scores.ee.has_value());
  ASSERT_TRUE(run.scores.ee_vs_unclamped_target.has_value());
  EXPECT_LT(run.scores.ee->error.position_mm.rmse, kBipu.ee_rmse_bound_mm);
  EXPECT_GT(run.scores.ee_vs_unclamped_target->error.position_mm.rmse, 5.0 * run.scores.ee->error.position_mm.rmse);
}

// With a 100 ms device delay the graph has no leader frame for the first 10 ticks; its action then is its reset
// value (zeros), not a command, and must not reach the follower, which holds at the leader's start instead.
TEST(FidelityTest, ActionsWaitForTheFirstLeaderFrame) {
  ClosedLoopConfig config;
  config.device_faults.delay_s = 0.1;
  const RunResult run = RunRecording(kAhe, config);
  EXPECT_EQ(run.stats.ticks - run.stats.actions_applied, 10);
  EXPECT_LT(std::abs(run.follower(9, static_cast<Eigen::Index>(Index(run.joints, "shoulder_lift"))) -
                     run.follower(0, static_cast<Eigen::Index>(Index(run.joints, "shoulder_lift")))),
            kNoStartJumpRad);
}

// --- The synthetic leaders and the table ---------------------------------------------------------------------------

class SyntheticProfileTest : public ::testing::TestWithParam<devices::LeaderProfile> {};

// Run as `teleopbench run` runs them: swinging about the scene's home keyframe. Not one tick touches the table.
TEST_P(SyntheticProfileTest, NeverTouchesTheTable) {
  const sim::Model model = sim::Model::FromFile(Repo(kScene));
  devices::ProfileLeaderConfig profile{.profile = GetParam(), .duration_s = 12.0};
  profile.center = SyntheticLeaderCenter(model, profile);
  devices::ProfileLeader leader(profile);
  ClosedLoopConfig config;
  config.duration_s = 12.0;
  const RunResult run = RunLoop(leader, config);
  EXPECT_EQ(run.stats.world_contact_ticks, 0);
}

INSTANTIATE_TEST_SUITE_P(Profiles, SyntheticProfileTest,
                         ::testing::Values(devices::LeaderProfile::kUpstream, devices::LeaderProfile::kStep,
                                           devices::LeaderProfile::kChirp, devices::LeaderProfile::kSweep),
                         [](const ::testing::TestParamInfo<devices::LeaderProfile>& param) {
                           return std::string(devices::LeaderProfileName(param.param));
                         });

// About q = 0, upstream's own signal drives the arm into the table: the counter sees it (measured 335 of 1201 ticks).
TEST(FidelityTest, UpstreamProfileAboutZeroTouchesTheTable) {
  devices::ProfileLeader leader(devices::ProfileLeaderConfig{.duration_s = 12.0});
  ClosedLoopConfig config;
  config.duration_s = 12.0;
  const RunResult run = RunLoop(leader, config);
  EXPECT_GT(run.stats.world_contact_ticks, 100);
}

TEST(FidelityTest, SyntheticCenterIsTheHomeKeyframe) {
  const sim::Model model = sim::Model::FromFile(Repo(kScene));
  const std::vector<double> center = SyntheticLeaderCenter(model, devices::ProfileLeaderConfig{});
  EXPECT_THAT(center, ::testing::ElementsAre(0.0, -1.0, 0.0, 0.0, 0.0));
}

}  // namespace
}  // namespace tb::loop
