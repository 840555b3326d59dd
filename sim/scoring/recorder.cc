#include "sim/scoring/recorder.h"

#include <cmath>
#include <set>
#include <utility>

#include "retarget/core/error.h"
#include "sim/scoring/time_series.h"

namespace tb::scoring {
namespace {

constexpr std::size_t kPoseSize = 7;

// A sample span of a tick: `expected` values, all finite; an unrecorded stream must be left empty.
void CheckTickSpan(std::string_view what, std::span<const double> values, std::size_t expected, std::size_t tick,
                   const std::vector<JointSpec>& joints) {
  TB_THROW_UNLESS(values.size() == expected, "Recorder::Record(): tick ", tick, ": ", what, " has ", values.size(),
                  " values, expected ", expected,
                  expected == 0 ? " (it is not recorded: enable it in RecorderConfig)" : "");
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      // Name the joint for joint vectors; poses have no joint names.
      const std::string_view label = what.starts_with("ee_") ? std::string_view("pose element") : joints[i].name;
      TB_THROW("Recorder::Record(): tick ", tick, ": ", what, " ", label, " [", i, "] is ", values[i],
               "; samples must be finite");
    }
  }
}

std::span<const double> Column(const Eigen::Ref<const Eigen::MatrixXd>& m, std::size_t j) {
  return {m.col(static_cast<Eigen::Index>(j)).data(), static_cast<std::size_t>(m.rows())};
}

// Scores `reference` against `follower`, per joint and pooled over the in_aggregate joints.
void ScoreTracking(std::span<const std::int64_t> t_ns, const Eigen::Ref<const Eigen::MatrixXd>& reference,
                   const Eigen::Ref<const Eigen::MatrixXd>& follower, const std::vector<JointSpec>& joints,
                   const LagConfig& lag_config, std::vector<TrackingScores>& per_joint, TrackingScores& aggregate) {
  per_joint.resize(joints.size());
  std::vector<double> pooled_errors;
  std::vector<std::size_t> pooled_joints;
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const std::span<const double> ref = Column(reference, j);
    const std::span<const double> fol = Column(follower, j);
    const std::vector<double> errors = TrackingErrors(ref, fol, joints[j].is_angle);
    TrackingScores& scores = per_joint[j];
    scores.error = ComputeErrorStats(errors);
    scores.lag = EstimateLag(t_ns, ref, fol, lag_config);
    scores.lag_compensated_rmse = scores.lag.lag_s
                                      ? LagCompensatedRmse(t_ns, ref, fol, *scores.lag.lag_s, joints[j].is_angle)
                                      : scores.error.rmse;
    if (joints[j].in_aggregate) {
      pooled_errors.insert(pooled_errors.end(), errors.begin(), errors.end());
      pooled_joints.push_back(j);
    }
  }
  aggregate = {};
  if (pooled_joints.empty()) return;
  aggregate.error = ComputeErrorStats(pooled_errors);
  const auto rows = reference.rows();
  const auto cols = static_cast<Eigen::Index>(pooled_joints.size());
  Eigen::MatrixXd pooled_reference(rows, cols);
  Eigen::MatrixXd pooled_follower(rows, cols);
  for (Eigen::Index c = 0; c < cols; ++c) {
    const auto j = static_cast<Eigen::Index>(pooled_joints[static_cast<std::size_t>(c)]);
    pooled_reference.col(c) = reference.col(j);
    pooled_follower.col(c) = follower.col(j);
  }
  aggregate.lag = EstimateLag(t_ns, pooled_reference, pooled_follower, lag_config);
  if (!aggregate.lag.lag_s) {
    aggregate.lag_compensated_rmse = aggregate.error.rmse;
    return;
  }
  // Every joint has the same overlap at one shift, so the pooled RMSE is the root of the mean of squares.
  double sum_sq = 0.0;
  for (std::size_t j : pooled_joints) {
    const double rmse = LagCompensatedRmse(t_ns, Column(reference, j), Column(follower, j), *aggregate.lag.lag_s,
                                           joints[j].is_angle);
    sum_sq += rmse * rmse;
  }
  aggregate.lag_compensated_rmse = std::sqrt(sum_sq / static_cast<double>(pooled_joints.size()));
}

Eigen::MatrixXd Positions(std::span<const Pose> poses) {
  Eigen::MatrixXd positions(static_cast<Eigen::Index>(poses.size()), 3);
  for (std::size_t k = 0; k < poses.size(); ++k) {
    for (Eigen::Index d = 0; d < 3; ++d) positions(static_cast<Eigen::Index>(k), d) = poses[k][static_cast<std::size_t>(d)];
  }
  return positions;
}

}  // namespace

Recorder::Recorder(RecorderConfig config) : config_(std::move(config)) {
  TB_THROW_UNLESS(!config_.joints.empty(), "Recorder(): no joints configured; expected at least one JointSpec");
  std::set<std::string> seen;
  for (const JointSpec& joint : config_.joints) {
    TB_THROW_UNLESS(!joint.name.empty(), "Recorder(): a joint has an empty name");
    TB_THROW_UNLESS(seen.insert(joint.name).second, "Recorder(): joint '", joint.name, "' is configured twice");
  }
  TB_THROW_UNLESS(config_.capacity_ticks > 0, "Recorder(): capacity_ticks is 0; expected the run's tick count");
  TB_THROW_UNLESS(std::isfinite(config_.nominal_period_s) && config_.nominal_period_s > 0.0,
                  "Recorder(): nominal_period_s is ", config_.nominal_period_s, "; expected the control period, > 0");
  const auto capacity = static_cast<Eigen::Index>(config_.capacity_ticks);
  const auto num_joints = static_cast<Eigen::Index>(config_.joints.size());
  t_ns_.resize(config_.capacity_ticks);
  command_.resize(capacity, num_joints);
  follower_.resize(capacity, num_joints);
  leader_.resize(config_.record_leader ? capacity : 0, num_joints);
  if (config_.record_ee_pose) {
    ee_target_.resize(config_.capacity_ticks);
    ee_achieved_.resize(config_.capacity_ticks);
  }
}

void Recorder::Record(const TickRecord& tick) {
  TB_THROW_UNLESS(num_ticks_ < config_.capacity_ticks, "Recorder::Record(): the recorder is full (capacity_ticks = ",
                  config_.capacity_ticks, "); size it for the run's duration times the control rate");
  TB_THROW_UNLESS(num_ticks_ == 0 || tick.t_ns > t_ns_[num_ticks_ - 1], "Recorder::Record(): tick ", num_ticks_,
                  ": t_ns = ", tick.t_ns, " is not after the previous tick's ", t_ns_[num_ticks_ ? num_ticks_ - 1 : 0],
                  "; timestamps must increase strictly");
  const std::size_t n = config_.joints.size();
  CheckTickSpan("command", tick.command, n, num_ticks_, config_.joints);
  CheckTickSpan("follower", tick.follower, n, num_ticks_, config_.joints);
  CheckTickSpan("leader", tick.leader, config_.record_leader ? n : 0, num_ticks_, config_.joints);
  CheckTickSpan("ee_target", tick.ee_target, config_.record_ee_pose ? kPoseSize : 0, num_ticks_, config_.joints);
  CheckTickSpan("ee_achieved", tick.ee_achieved, config_.record_ee_pose ? kPoseSize : 0, num_ticks_, config_.joints);

  const auto row = static_cast<Eigen::Index>(num_ticks_);
  t_ns_[num_ticks_] = tick.t_ns;
  for (std::size_t j = 0; j < n; ++j) {
    const auto col = static_cast<Eigen::Index>(j);
    command_(row, col) = tick.command[j];
    follower_(row, col) = tick.follower[j];
    if (config_.record_leader) leader_(row, col) = tick.leader[j];
  }
  if (config_.record_ee_pose) {
    std::copy(tick.ee_target.begin(), tick.ee_target.end(), ee_target_[num_ticks_].begin());
    std::copy(tick.ee_achieved.begin(), tick.ee_achieved.end(), ee_achieved_[num_ticks_].begin());
  }
  ++num_ticks_;
}

RunScores Recorder::Compute() const {
  TB_THROW_UNLESS(num_ticks_ >= 2, "Recorder::Compute(): ", num_ticks_, " ticks recorded; expected at least 2");
  const std::span<const std::int64_t> t = time_ns();
  const ScoringConfig& scoring = config_.scoring;
  RunScores scores;
  scores.num_ticks = num_ticks_;
  scores.duration_s = static_cast<double>(t.back() - t.front()) * 1e-9;
  scores.cadence = ComputeCadence(t, config_.nominal_period_s, scoring.late_factor);

  std::vector<TrackingScores> command_tracking;
  ScoreTracking(t, command(), follower(), config_.joints, scoring.lag, command_tracking,
                scores.aggregate_command_vs_follower);
  std::vector<TrackingScores> leader_tracking;
  if (config_.record_leader) {
    scores.aggregate_leader_vs_follower.emplace();
    ScoreTracking(t, leader(), follower(), config_.joints, scoring.lag, leader_tracking,
                  *scores.aggregate_leader_vs_follower);
  }

  scores.joints.resize(config_.joints.size());
  for (std::size_t j = 0; j < config_.joints.size(); ++j) {
    const JointSpec& spec = config_.joints[j];
    const std::span<const double> cmd = Column(command(), j);
    const std::span<const double> fol = Column(follower(), j);
    JointScores& joint = scores.joints[j];
    joint.name = spec.name;
    joint.command_vs_follower = command_tracking[j];
    if (config_.record_leader) joint.leader_vs_follower = leader_tracking[j];
    joint.command_ldj = LogDimensionlessJerk(t, cmd, scoring.smoothness);
    joint.follower_ldj = LogDimensionlessJerk(t, fol, scoring.smoothness);
    joint.command_jumps = CountJumps(cmd, scoring.jump_threshold, spec.is_angle);
    joint.follower_jumps = CountJumps(fol, scoring.jump_threshold, spec.is_angle);
    joint.stalls = CountStalls(t, cmd, fol, scoring.stall, spec.is_angle);
  }

  if (config_.record_ee_pose) {
    PoseScores& ee = scores.ee.emplace();
    ee.error = ComputePoseErrors(ee_target(), ee_achieved());
    ee.target_ldj = LogDimensionlessJerk(t, Positions(ee_target()), scoring.smoothness);
    ee.achieved_ldj = LogDimensionlessJerk(t, Positions(ee_achieved()), scoring.smoothness);
  }
  return scores;
}

}  // namespace tb::scoring
