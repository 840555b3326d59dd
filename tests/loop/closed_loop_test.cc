// ClosedLoop on the SO-101 follower: measured tracking of synthetic leaders, an injected delay recovered from the
// recorded series, a mis-calibrated leader, task mode and IK, determinism, construction errors and fault counts.
//
// The thresholds are measurements of this loop (Release build, MuJoCo 2.2.2, scenes/so101_follower.xml) times a
// stated margin; each constant says what was measured.

#include "sim/loop/closed_loop.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "devices/profile_leader.h"
#include "retarget/core/error.h"
#include "retarget/pipeline/pipeline_file.h"
#include "sim/mujoco/model.h"
#include "tests/support/repo.h"
#include "sim/scoring/lag.h"

namespace tb::loop {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

using tb::testing::Repo;
const std::string kScene(tb::testing::kSo101Scene);
const std::string kJointPipeline(tb::testing::kSo101JointPipeline);
const std::string kTaskPipeline(tb::testing::kSo101TaskPipeline);
constexpr std::size_t kArmJoints = 5;  // the scored joints before the gripper, whose units differ from the leader's

// One closed-loop run's set-up.
struct RunSpec {
  std::string preset = "kp998_kv";
  std::string pipeline = kJointPipeline;
  devices::ProfileLeaderConfig leader;
  ClosedLoopConfig loop;
};

// Everything a test reads back from a run, copied out of the loop.
struct RunResult {
  ClosedLoopStats stats;
  scoring::RunScores scores;
  std::vector<std::string> joints;
  std::vector<std::int64_t> t_ns;
  Eigen::MatrixXd command;
  Eigen::MatrixXd follower;
  Eigen::MatrixXd leader;
};

RunResult RunOnce(const RunSpec& spec) {
  const sim::Model model = sim::Model::FromFile(Repo(kScene), sim::LoadOptions{spec.preset});
  retarget::Graph graph = pipeline::LoadPipelineFile(Repo(spec.pipeline));
  devices::ProfileLeaderConfig leader_config = spec.leader;
  leader_config.duration_s = spec.loop.duration_s;  // chirp and sweep span the whole run
  devices::ProfileLeader leader(leader_config);
  ClosedLoop loop(spec.loop, leader, graph, model);
  loop.Run();
  const scoring::Recorder& recorder = loop.recorder();
  return RunResult{loop.stats(),
                   loop.ComputeScores(),
                   loop.scored_joints(),
                   std::vector<std::int64_t>(recorder.time_ns().begin(), recorder.time_ns().end()),
                   recorder.command(),
                   recorder.follower(),
                   recorder.leader()};
}

// A spec with the given profile, amplitude, chirp band and duration.
RunSpec ProfileSpec(devices::LeaderProfile profile, double amplitude, double duration_s) {
  RunSpec spec;
  spec.leader.profile = profile;
  spec.leader.amplitude = amplitude;
  spec.loop.duration_s = duration_s;
  return spec;
}

double AggregateRmse(const RunResult& run) { return run.scores.aggregate_command_vs_follower.error.rmse; }


// The mean of leader - follower of one joint over the run: the part of the error a constant offset moves.
double MeanError(const RunResult& run, std::size_t joint) {
  const Eigen::Index j = static_cast<Eigen::Index>(joint);
  return (run.leader.col(j) - run.follower.col(j)).mean();
}

const scoring::ErrorStats& LeaderError(const RunResult& run, std::size_t joint) {
  return run.scores.joints[joint].leader_vs_follower.value().error;
}

std::size_t JointIndex(const RunResult& run, const std::string& name) {
  const auto it = std::find(run.joints.begin(), run.joints.end(), name);
  EXPECT_NE(it, run.joints.end()) << name << " is not scored";
  return static_cast<std::size_t>(it - run.joints.begin());
}

// A chirp every preset can follow: 0.1 rad from 0.1 to 1 Hz, so the leader's speed stays under
// 2 pi * 1 Hz * 0.1 rad = 0.63 rad/s, below even kp998's speed cap (kp998 folds kv into a joint damping of
// 3.331 N·m·s/rad while the actuator force is limited to 3.35 N·m, so it cannot move much faster than
// 3.35 / 3.331 ≈ 1 rad/s; measured 1.30 rad/s at most on the upstream profile, gravity helping).
constexpr double kSlowChirpAmplitude = 0.1;
constexpr double kSlowChirpEndHz = 1.0;
constexpr double kRunS = 6.0;

RunSpec SlowChirp() {
  RunSpec spec = ProfileSpec(devices::LeaderProfile::kChirp, kSlowChirpAmplitude, kRunS);
  spec.leader.chirp_end_hz = kSlowChirpEndHz;
  return spec;
}

// --- 1. Tracking -----------------------------------------------------------------------------------------------

// Measured aggregate command -> follower RMSE on the slow chirp with kp998_kv: 8.6e-4 rad over 6 s (max 5.2e-3
// rad; kp998 gives the same on so slow a signal). The bound is about 2.3x that: room for another compiler or
// libm, far below the 2.0e-2 rad of kp17.8 on the same input.
constexpr double kSlowChirpRmseBound = 2e-3;
// kp17.8 on the slow chirp measured 2.05e-2 rad, 24x kp998_kv's: it must stay at least 5x worse.
constexpr double kSoftPresetFactor = 5.0;
// The upstream profile (0.6 rad at 2 pi / 90 per 90 Hz frame: 3.8 rad/s peak) is far beyond kp998's speed cap;
// measured RMSE 0.544 rad. Any value above this floor says the follower is speed-limited, not tracking.
constexpr double kUpstreamRmseFloor = 0.3;

TEST(ClosedLoopTest, Kp998KvTracksASlowChirp) {
  const RunResult run = RunOnce(SlowChirp());
  EXPECT_EQ(run.stats.ticks, static_cast<std::int64_t>(std::floor(kRunS * 100.0)) + 1);
  EXPECT_GT(AggregateRmse(run), 0.0);
  EXPECT_LT(AggregateRmse(run), kSlowChirpRmseBound);
  for (std::size_t kind = 0; kind < sim::kNumWarningKinds; ++kind) {
    EXPECT_EQ(run.stats.mujoco_warnings[kind], 0) << sim::StepWarnings::KindName(kind);
  }
}

TEST(ClosedLoopTest, Kp17_8TracksWorseThanKp998Kv) {
  RunSpec soft = SlowChirp();
  soft.preset = "kp17.8";
  const double stiff_rmse = AggregateRmse(RunOnce(SlowChirp()));
  const double soft_rmse = AggregateRmse(RunOnce(soft));
  EXPECT_GT(soft_rmse, kSoftPresetFactor * stiff_rmse);
  // Not against every preset on every input: on the upstream profile kp17.8 beats kp998, whose folded damping
  // caps its speed. The slow chirp is the fair comparison.
}

TEST(ClosedLoopTest, UpstreamProfileIsBeyondTheKp998SpeedCap) {
  RunSpec spec = ProfileSpec(devices::LeaderProfile::kUpstream, 0.6, kRunS);
  spec.preset = "kp998";
  const RunResult run = RunOnce(spec);
  EXPECT_GT(AggregateRmse(run), kUpstreamRmseFloor);
}

// --- 2. Latency ------------------------------------------------------------------------------------------------

constexpr double kInjectedDelayS = 0.1;
constexpr double kControlPeriodS = 0.01;  // 100 Hz, the default control rate

// The recorded leader is the device value before the device link, the command is ctrl after it, and in joint
// mode with the identity pipeline the graph adds no delay of its own: the leader -> command lag is the injected
// delay alone (measured 0.09999 s; 0 without it). The leader -> follower lag minus the undelayed run's isolates
// it too (measured 0.09810 - (-0.00189) s): the follower adds no measurable lag on the slow chirp.
TEST(ClosedLoopTest, InjectedDeviceDelayIsEstimatedWithinOneControlPeriod) {
  RunSpec delayed = SlowChirp();
  delayed.loop.device_faults.delay_s = kInjectedDelayS;
  const RunResult base = RunOnce(SlowChirp());
  const RunResult run = RunOnce(delayed);
  constexpr Eigen::Index kArm = static_cast<Eigen::Index>(kArmJoints);

  const scoring::LagEstimate command_lag =
      scoring::EstimateLag(run.t_ns, run.leader.leftCols(kArm), run.command.leftCols(kArm));
  ASSERT_EQ(command_lag.status, scoring::LagStatus::kOk);
  EXPECT_NEAR(*command_lag.lag_s, kInjectedDelayS, kControlPeriodS);

  const scoring::LagEstimate& base_lag = base.scores.aggregate_leader_vs_follower.value().lag;
  const scoring::LagEstimate& delayed_lag = run.scores.aggregate_leader_vs_follower.value().lag;
  ASSERT_EQ(base_lag.status, scoring::LagStatus::kOk);
  ASSERT_EQ(delayed_lag.status, scoring::LagStatus::kOk);
  EXPECT_NEAR(*delayed_lag.lag_s - *base_lag.lag_s, kInjectedDelayS, kControlPeriodS);
}

// --- 3. A mis-calibrated leader --------------------------------------------------------------------------------

constexpr double kLeaderOffsetRad = 0.1;
// The follower tracks leader + offset, so leader - follower moves by the offset, give or take the tracking error:
// measured elbow_flex MAE 0.10027 rad and mean error 0.09978 rad; the undelayed tracking error is at most 3.8e-3
// rad on that joint, which bounds the deviation. 5e-3 rad holds it with a little room.
constexpr double kOffsetTolerance = 5e-3;
// The other joints move by what the elbow's offset changes in their gravity load: measured at most 1.3e-5 rad of
// MAE (measured at most 4.6e-6 rad, shoulder_lift, which carries the elbow). 1e-4 rad says "unchanged" at 1/1000
// of the offset.
constexpr double kCouplingTolerance = 1e-4;
// A flipped joint follows -leader, so the error is 2 x leader: its max is 2 x the amplitude (measured 0.200115
// rad for 0.1 rad) and its RMSE twice the leader's RMS; 2e-3 rad is about the tracking error on that joint.
constexpr double kFlipTolerance = 2e-3;

TEST(ClosedLoopTest, LeaderOffsetRaisesThatJointsErrorByTheOffset) {
  RunSpec offset = SlowChirp();
  offset.loop.device_faults.offsets = {{"elbow_flex", kLeaderOffsetRad}};
  const RunResult base = RunOnce(SlowChirp());
  const RunResult run = RunOnce(offset);
  const std::size_t elbow = JointIndex(run, "elbow_flex");
  // leader - follower = leader - (leader + offset): the mean error moves by -offset.
  EXPECT_NEAR(MeanError(run, elbow) - MeanError(base, elbow), -kLeaderOffsetRad, kOffsetTolerance);
  EXPECT_NEAR(LeaderError(run, elbow).mae, kLeaderOffsetRad, kOffsetTolerance);
  for (std::size_t j = 0; j < kArmJoints; ++j) {
    if (j == elbow) continue;
    EXPECT_NEAR(LeaderError(run, j).mae, LeaderError(base, j).mae, kCouplingTolerance) << run.joints[j];
  }
}

TEST(ClosedLoopTest, LeaderSignFlipDoublesThatJointsError) {
  RunSpec flipped = SlowChirp();
  flipped.loop.device_faults.sign_flips = {"wrist_roll"};
  const RunResult run = RunOnce(flipped);
  const std::size_t roll = JointIndex(run, "wrist_roll");
  const Eigen::Index column = static_cast<Eigen::Index>(roll);
  const double leader_rms = std::sqrt(run.leader.col(column).squaredNorm() / static_cast<double>(run.leader.rows()));
  EXPECT_NEAR(LeaderError(run, roll).max_abs, 2.0 * kSlowChirpAmplitude, kFlipTolerance);
  EXPECT_NEAR(LeaderError(run, roll).rmse, 2.0 * leader_rms, kFlipTolerance);
}

// --- 4. Task space ---------------------------------------------------------------------------------------------

// The slow chirp through the leader URDF's forward kinematics, IK and the kp998_kv follower: measured end-effector
// position error RMSE 0.794 mm, max 3.21 mm (the tracking lag of a moving target; IK converges every tick to
// 1e-5 m). The bounds are about 2x.
constexpr double kTaskPositionRmseBoundMm = 1.5;
constexpr double kTaskPositionMaxBoundMm = 6.0;
// A workspace scale of 5 puts the SO-101's ~0.3 m reach at ~1.5 m: measured every tick not converged, with a
// residual of 1.87 m at worst. Half a metre is unreachable by any reading.
constexpr double kUnreachableScale = 5.0;
constexpr double kUnreachableResidualFloorM = 0.5;

RunSpec TaskSpec() {
  RunSpec spec = SlowChirp();
  spec.pipeline = kTaskPipeline;
  spec.loop.action_mode = ActionMode::kTask;
  return spec;
}

TEST(ClosedLoopTest, TaskModeTracksASlowProfileInPosition) {
  const RunResult run = RunOnce(TaskSpec());
  ASSERT_TRUE(run.scores.ee.has_value());
  EXPECT_GT(run.scores.ee->error.position_mm.rmse, 0.0);
  EXPECT_LT(run.scores.ee->error.position_mm.rmse, kTaskPositionRmseBoundMm);
  EXPECT_LT(run.scores.ee->error.position_mm.max_abs, kTaskPositionMaxBoundMm);
  EXPECT_EQ(run.stats.ik_not_converged, 0);
}

TEST(ClosedLoopTest, TaskModeReportsUnreachableTargets) {
  RunSpec spec = TaskSpec();
  spec.loop.task.workspace_scale = kUnreachableScale;
  const RunResult run = RunOnce(spec);
  EXPECT_GT(run.stats.ik_not_converged, 0);
  EXPECT_LE(run.stats.ik_not_converged, run.stats.actions_applied);
  EXPECT_GT(run.stats.ik_max_position_error_m, kUnreachableResidualFloorM);
}

// --- 5. Determinism --------------------------------------------------------------------------------------------

void ExpectIdenticalScores(const scoring::TrackingScores& a, const scoring::TrackingScores& b) {
  EXPECT_EQ(a.error.rmse, b.error.rmse);
  EXPECT_EQ(a.error.mae, b.error.mae);
  EXPECT_EQ(a.error.max_abs, b.error.max_abs);
  EXPECT_EQ(a.error.p95_abs, b.error.p95_abs);
  EXPECT_EQ(a.lag.lag_s, b.lag.lag_s);
  EXPECT_EQ(a.lag_compensated_rmse, b.lag_compensated_rmse);
}

RunSpec FaultySpec(std::uint64_t seed) {
  RunSpec spec = SlowChirp();
  spec.loop.device_faults.dropout_probability = 0.1;
  spec.loop.device_faults.jitter_s = 0.02;
  spec.loop.device_faults.noise_stddev = 1e-3;
  spec.loop.device_faults.seed = seed;
  spec.loop.actuator_faults.dropout_probability = 0.05;
  spec.loop.actuator_faults.seed = seed + 1;
  return spec;
}

TEST(ClosedLoopTest, SameInputsAndSeedGiveBitIdenticalRuns) {
  const RunResult a = RunOnce(FaultySpec(7));
  const RunResult b = RunOnce(FaultySpec(7));
  EXPECT_EQ(a.t_ns, b.t_ns);
  EXPECT_TRUE(a.command == b.command);  // exact, not approximate
  EXPECT_TRUE(a.follower == b.follower);
  EXPECT_TRUE(a.leader == b.leader);
  ExpectIdenticalScores(a.scores.aggregate_command_vs_follower, b.scores.aggregate_command_vs_follower);
  ExpectIdenticalScores(a.scores.aggregate_leader_vs_follower.value(), b.scores.aggregate_leader_vs_follower.value());
  EXPECT_EQ(a.stats.device_link.dropped, b.stats.device_link.dropped);

  const RunResult c = RunOnce(FaultySpec(8));
  EXPECT_EQ(a.t_ns, c.t_ns);
  EXPECT_FALSE(a.command == c.command);
  EXPECT_FALSE(a.follower == c.follower);
  EXPECT_NE(a.scores.aggregate_command_vs_follower.error.rmse, c.scores.aggregate_command_vs_follower.error.rmse);
  EXPECT_NE(a.stats.device_link.dropped, c.stats.device_link.dropped);
}

// --- 6. Construction errors ------------------------------------------------------------------------------------

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Replaces every occurrence of `from` in `text`.
std::string ReplaceAll(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
  return text;
}

TEST(ClosedLoopTest, ActionLabelWithoutAnActuatorListsBothSides) {
  // The joint pipeline with its action's last arm label renamed to a joint the SO-101 does not have.
  const std::string yaml = ReplaceAll(ReadText(Repo(kJointPipeline)), "wrist_roll, gripper]", "elbow_roll, gripper]");
  ASSERT_NE(yaml.find("elbow_roll"), std::string::npos);
  const std::filesystem::path path = std::filesystem::path(::testing::TempDir()) / "tb_elbow_roll_pipeline.yaml";
  std::ofstream(path) << yaml;
  const sim::Model model = sim::Model::FromFile(Repo(kScene), sim::LoadOptions{"kp998_kv"});
  retarget::Graph graph = pipeline::LoadPipelineFile(path);
  devices::ProfileLeader leader(devices::ProfileLeaderConfig{});
  ClosedLoopConfig config;
  EXPECT_THAT([&] { ClosedLoop loop(config, leader, graph, model); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("elbow_roll"), HasSubstr("action labels"),
                                             HasSubstr("actuated joints"), HasSubstr("wrist_roll"))));
  std::filesystem::remove(path);
}

// Sim time is the clock: physics must advance exactly one control period per tick.
TEST(ClosedLoopTest, ATickThatIsNotOneControlPeriodOfPhysicsIsRefused) {
  const sim::Model model = sim::Model::FromFile(Repo(kScene), sim::LoadOptions{"kp998_kv"});  // timestep 2 ms
  retarget::Graph graph = pipeline::LoadPipelineFile(Repo(kJointPipeline));
  devices::ProfileLeader leader(devices::ProfileLeaderConfig{});
  ClosedLoopConfig config;
  config.substeps = 7;  // 14 ms of physics in a 10 ms tick
  EXPECT_THAT([&] { ClosedLoop loop(config, leader, graph, model); },
              ThrowsMessage<tb::Error>(HasSubstr("7 substeps x timestep 0.002 s = 0.014 s of physics per tick, but "
                                                 "the control period is 0.01 s")));
  config.substeps = 0;
  config.control_rate_hz = 300.0;  // 3.33 ms: no whole number of 2 ms steps
  EXPECT_THAT([&] { ClosedLoop loop(config, leader, graph, model); },
              ThrowsMessage<tb::Error>(HasSubstr("of physics per tick, but the control period is")));
  config.control_rate_hz = 1000.0;  // 1 ms: shorter than one step
  EXPECT_THAT([&] { ClosedLoop loop(config, leader, graph, model); },
              ThrowsMessage<tb::Error>(HasSubstr("has timestep 0.002 s; it must be > 0 and at most the control "
                                                 "period 0.001 s")));
  config.control_rate_hz = 500.0;  // 2 ms: one step per tick is fine
  EXPECT_NO_THROW(ClosedLoop(config, leader, graph, model));
}

TEST(ClosedLoopTest, ARunTooLargeForMemoryIsRefusedBeforeAllocating) {
  const sim::Model model = sim::Model::FromFile(Repo(kScene), sim::LoadOptions{"kp998_kv"});
  retarget::Graph graph = pipeline::LoadPipelineFile(Repo(kJointPipeline));
  devices::ProfileLeader leader(devices::ProfileLeaderConfig{});
  ClosedLoopConfig config;
  config.duration_s = 86400.0;
  config.control_rate_hz = 500.0;
  EXPECT_THAT([&] { ClosedLoop loop(config, leader, graph, model); },
              ThrowsMessage<tb::Error>(HasSubstr("records 43200001 ticks, about ")));
}

TEST(ClosedLoopTest, ALeaderWithoutAJointThePipelineNeedsIsRefusedBeforeTheRun) {
  const sim::Model model = sim::Model::FromFile(Repo(kScene), sim::LoadOptions{"kp998_kv"});
  retarget::Graph graph = pipeline::LoadPipelineFile(Repo(kJointPipeline));
  devices::ProfileLeaderConfig partial;
  partial.joint_names = {"shoulder_pan", "shoulder_lift", "gripper"};
  devices::ProfileLeader leader(partial);
  ClosedLoopConfig config;
  config.duration_s = 1.0;
  config.leader_description = "--stream 'partial.csv'";
  ClosedLoop loop(config, leader, graph, model);
  EXPECT_THAT([&] { loop.Run(); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("--stream 'partial.csv' has no joint [elbow_flex, wrist_flex, "
                                                       "wrist_roll] that node 'leader' needs"),
                                             HasSubstr("its frames name [shoulder_pan, shoulder_lift, gripper]"))));
  EXPECT_EQ(loop.stats().ticks, 0) << "nothing ran";
}

TEST(ClosedLoopTest, TaskModeNamesTheExpectedActionWidth) {
  const sim::Model model = sim::Model::FromFile(Repo(kScene), sim::LoadOptions{"kp998_kv"});
  retarget::Graph graph = pipeline::LoadPipelineFile(Repo(kJointPipeline));  // 6 joint targets
  devices::ProfileLeader leader(devices::ProfileLeaderConfig{});
  ClosedLoopConfig config;
  config.action_mode = ActionMode::kTask;
  EXPECT_THAT([&] { ClosedLoop loop(config, leader, graph, model); },
              ThrowsMessage<tb::Error>(AllOf(HasSubstr("8 values [x, y, z, qx, qy, qz, qw, gripper]"),
                                             HasSubstr("got 6"))));
}

// --- 7. Fault counts -------------------------------------------------------------------------------------------

constexpr double kDropout = 0.3;
// The dropped fraction of n Bernoulli(0.3) draws has a standard deviation of sqrt(0.3 * 0.7 / n) = 0.020 for the
// 541 samples of 6 s at 90 Hz; measured 0.268 with seed 1. ±0.05 is 2.5 sigma.
constexpr double kDropoutTolerance = 0.05;
// Holding the last frame through the losses: measured aggregate RMSE 3.0e-3 rad against 8.6e-4 without.
constexpr double kHeldRmseBound = 1e-2;

TEST(ClosedLoopTest, DeviceDropoutIsCountedAndTheLoopHolds) {
  RunSpec spec = SlowChirp();
  spec.loop.device_faults.dropout_probability = kDropout;
  const RunResult run = RunOnce(spec);
  const FaultCounters& link = run.stats.device_link;
  ASSERT_GT(link.pushed, 0);
  EXPECT_NEAR(static_cast<double>(link.dropped) / static_cast<double>(link.pushed), kDropout, kDropoutTolerance);
  EXPECT_EQ(link.delivered, run.stats.frames_to_graph);
  EXPECT_EQ(link.pushed, link.delivered + link.dropped + link.overwritten + link.overflowed);
  EXPECT_EQ(run.stats.ticks, static_cast<std::int64_t>(run.t_ns.size()));
  EXPECT_TRUE(run.follower.allFinite());
  EXPECT_LT(AggregateRmse(run), kHeldRmseBound);
}

}  // namespace
}  // namespace tb::loop
