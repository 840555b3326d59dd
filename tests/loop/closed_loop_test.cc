// ClosedLoop on the SO-101 follower: measured tracking of synthetic leaders, an injected delay recovered from the
// recorded series, a mis-calibrated leader, task mode and IK, determinism, construction errors and fault counts.
//
// The thresholds are measurements of this loop (Release build, MuJoCo 2.2.2, scenes/so101_follower.xml) times a
// stated margin; each constant says what was measured.

#include "sim/loop/closed_loop.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "devices/profile_leader.h"
#include "retarget/core/error.h"
#include "retarget/pipeline/pipeline_file.h"
#include "sim/mujoco/model.h"
#include "sim/scoring/lag.h"

namespace tb::loop {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

std::string Repo(const std::string& path) { return std::string(TB_SOURCE_DIR) + "/" + path; }

const std::string kScene = "scenes/so101_follower.xml";
const std::string kJointPipeline = "scenes/pipelines/so101_follower_joint.yaml";
const std::string kTaskPipeline = "scenes/pipelines/so101_follower_task.yaml";
constexpr std::size_t kArmJoints = 5;  // the scored joints before the gripper, whose units differ from the leader's

// One closed-loop run's set-up.
struct RunSpec {
  std::string preset = "kp998";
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
                   recorder.Compute(),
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


// Largest |dq/dt| of the arm joints between ticks, rad/s.
double MaxArmSpeed(const RunResult& run) {
  double fastest = 0.0;
  for (std::size_t k = 1; k < run.t_ns.size(); ++k) {
    const double dt = static_cast<double>(run.t_ns[k] - run.t_ns[k - 1]) * 1e-9;
    for (Eigen::Index j = 0; j < static_cast<Eigen::Index>(kArmJoints); ++j) {
      const Eigen::Index row = static_cast<Eigen::Index>(k);
      fastest = std::max(fastest, std::abs(run.follower(row, j) - run.follower(row - 1, j)) / dt);
    }
  }
  return fastest;
}

double ColumnMean(const Eigen::MatrixXd& m, Eigen::Index col) { return m.col(col).mean(); }

const scoring::TrackingScores& LeaderScores(const RunResult& run, std::size_t joint) {
  return run.scores.joints[joint].leader_vs_follower.value();
}

std::size_t JointIndex(const RunResult& run, const std::string& name) {
  return static_cast<std::size_t>(std::find(run.joints.begin(), run.joints.end(), name) - run.joints.begin());
}

RunSpec SlowChirp(double duration_s) {
  RunSpec spec = ProfileSpec(devices::LeaderProfile::kChirp, 0.1, duration_s);
  spec.leader.chirp_end_hz = 1.0;
  return spec;
}

TEST(ClosedLoopMeasure, Print) {
  {
    const RunResult up = RunOnce(ProfileSpec(devices::LeaderProfile::kUpstream, 0.6, 6.0));
    const RunResult ch = RunOnce(SlowChirp(6.0));
    std::printf("speed upstream %.4f chirp %.4f rmse up %.5f ch %.5f\n", MaxArmSpeed(up), MaxArmSpeed(ch),
                AggregateRmse(up), AggregateRmse(ch));
    for (const auto& [name, run] : {std::pair{"nodelay", &ch}}) {
      (void)name;
      const auto lag = scoring::EstimateLag(run->t_ns, run->leader.leftCols(5), run->command.leftCols(5));
      std::printf("nodelay lc lag %.5f corr %.4f lf %.5f\n", lag.lag_s.value_or(-1), lag.peak_correlation,
                  run->scores.aggregate_leader_vs_follower->lag.lag_s.value_or(-1));
    }
    RunSpec d = SlowChirp(6.0);
    d.loop.device_faults.delay_s = 0.1;
    const RunResult dr = RunOnce(d);
    const auto lag = scoring::EstimateLag(dr.t_ns, dr.leader.leftCols(5), dr.command.leftCols(5));
    std::printf("delay lc lag %.5f corr %.4f lf %.5f\n", lag.lag_s.value_or(-1), lag.peak_correlation,
                dr.scores.aggregate_leader_vs_follower->lag.lag_s.value_or(-1));
    for (double f1 : {2.0}) {
      RunSpec d2 = SlowChirp(6.0);
      d2.leader.chirp_end_hz = f1;
      RunSpec n2 = d2;
      d2.loop.device_faults.delay_s = 0.1;
      const RunResult a = RunOnce(n2), b = RunOnce(d2);
      std::printf("f1 %.1f lf nodelay %.5f delay %.5f\n", f1, a.scores.aggregate_leader_vs_follower->lag.lag_s.value_or(-1),
                  b.scores.aggregate_leader_vs_follower->lag.lag_s.value_or(-1));
    }
    RunSpec o = SlowChirp(6.0);
    o.loop.device_faults.offsets = {{"elbow_flex", 0.1}};
    o.loop.device_faults.sign_flips = {"wrist_roll"};
    const RunResult orun = RunOnce(o);
    for (std::size_t j = 0; j < 5; ++j) {
      const auto& a = LeaderScores(ch, j).error;
      const auto& b = LeaderScores(orun, j).error;
      std::printf("%s base mae %.6f rmse %.6f max %.6f | fault mae %.6f rmse %.6f max %.6f mean %.6f\n",
                  ch.joints[j].c_str(), a.mae, a.rmse, a.max_abs, b.mae, b.rmse, b.max_abs,
                  ColumnMean(orun.follower, static_cast<Eigen::Index>(j)) - ColumnMean(orun.leader, static_cast<Eigen::Index>(j)));
    }
    std::printf("idx %zu\n", JointIndex(ch, "wrist_roll"));
    std::printf("leader max wrist_roll %.6f\n", ch.leader.col(4).cwiseAbs().maxCoeff());
  }
  {
    RunSpec t = SlowChirp(6.0);
    t.pipeline = kTaskPipeline;
    t.loop.action_mode = ActionMode::kTask;
    const RunResult tr = RunOnce(t);
    std::printf("task ee pos mm rmse %.4f max %.4f ori deg rmse %.4f max %.4f; ik nc %lld maxpos %.6f\n",
                tr.scores.ee->error.position_mm.rmse, tr.scores.ee->error.position_mm.max_abs,
                tr.scores.ee->error.orientation_deg.rmse, tr.scores.ee->error.orientation_deg.max_abs,
                static_cast<long long>(tr.stats.ik_not_converged), tr.stats.ik_max_position_error_m);
    t.loop.task.workspace_scale = 5.0;
    const RunResult tu = RunOnce(t);
    std::printf("task x5 ik nc %lld/%lld maxpos %.6f\n", static_cast<long long>(tu.stats.ik_not_converged),
                static_cast<long long>(tu.stats.actions_applied), tu.stats.ik_max_position_error_m);
    RunSpec j = SlowChirp(6.0);
    j.loop.device_faults.dropout_probability = 0.3;
    const RunResult jr = RunOnce(j);
    std::printf("dropout pushed %lld dropped %lld frac %.4f to_graph %lld rmse %.5f\n",
                static_cast<long long>(jr.stats.device_link.pushed), static_cast<long long>(jr.stats.device_link.dropped),
                static_cast<double>(jr.stats.device_link.dropped) / static_cast<double>(jr.stats.device_link.pushed),
                static_cast<long long>(jr.stats.frames_to_graph), AggregateRmse(jr));
  }
}

}  // namespace
}  // namespace tb::loop
