#include "sim/scoring/recorder.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>

#include "retarget/core/error.h"
#include "sim/scoring/time_series.h"

namespace tb::scoring {
namespace {

// A sample span of a tick: `expected` values, all finite; an unrecorded stream must be left empty.
void CheckTickSpan(std::string_view what, std::span<const double> values, std::size_t expected, std::size_t tick,
                   const std::vector<JointSpec>& joints) {
  TB_THROW_UNLESS(values.size() == expected, "Recorder::Record(): tick ", tick, ": ", what, " has ", values.size(),
                  " values, expected ", expected,
                  expected == 0 ? " (it is not recorded: enable it in RecorderConfig)" : "");
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      TB_THROW("Recorder::Record(): tick ", tick, ": ", what, " ", joints[i].name, " [", i, "] is ", values[i],
               "; samples must be finite");
    }
  }
}

std::span<const double> Column(const Eigen::Ref<const Eigen::MatrixXd>& m, std::size_t j) {
  return {m.col(static_cast<Eigen::Index>(j)).data(), static_cast<std::size_t>(m.rows())};
}

// Scores `reference` against `follower`, per joint and pooled over the in_aggregate joints; joints whose `scored`
// entry is false are skipped (their per_joint entry is left default).
void ScoreTracking(std::span<const std::int64_t> t_ns, const Eigen::Ref<const Eigen::MatrixXd>& reference,
                   const Eigen::Ref<const Eigen::MatrixXd>& follower, const std::vector<JointSpec>& joints,
                   const std::vector<bool>& scored, const LagConfig& lag_config,
                   std::vector<TrackingScores>& per_joint, TrackingScores& aggregate) {
  per_joint.resize(joints.size());
  std::vector<double> pooled_errors;
  std::vector<std::size_t> pooled_joints;
  for (std::size_t j = 0; j < joints.size(); ++j) {
    if (!scored[j]) continue;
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

void CheckPoseSeries(std::string_view what, const std::vector<Pose>& poses, std::size_t expected) {
  TB_THROW_UNLESS(poses.size() == expected, "Recorder::SetEePoses(): ", what, " has ", poses.size(),
                  " poses; expected one per recorded tick (", expected, ")");
  for (std::size_t k = 0; k < poses.size(); ++k) {
    for (double value : poses[k]) {
      TB_THROW_UNLESS(std::isfinite(value), "Recorder::SetEePoses(): ", what, " at tick ", k, " has a non-finite value");
    }
  }
}

double MaxStepMm(std::span<const Pose> poses) {
  double largest = 0.0;
  for (std::size_t k = 1; k < poses.size(); ++k) largest = std::max(largest, PositionErrorMm(poses[k - 1], poses[k]));
  return largest;
}

PoseScores ScorePoses(std::span<const std::int64_t> t, std::span<const Pose> target, std::span<const Pose> achieved,
                      const SmoothnessConfig& smoothness);

Eigen::MatrixXd Positions(std::span<const Pose> poses) {
  Eigen::MatrixXd positions(static_cast<Eigen::Index>(poses.size()), 3);
  for (std::size_t k = 0; k < poses.size(); ++k) {
    for (Eigen::Index d = 0; d < 3; ++d) positions(static_cast<Eigen::Index>(k), d) = poses[k][static_cast<std::size_t>(d)];
  }
  return positions;
}

}  // namespace

Recorder::Recorder(RecorderConfig config) : config_(std::move(config)) {
  TB_THROW_UNLESS(!config_.joints.empty() || config_.allow_no_joints,
                  "Recorder(): no joints configured; expected at least one JointSpec");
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
}

void Recorder::Clear() {
  num_ticks_ = 0;
  ee_target_.clear();
  ee_achieved_.clear();
  ee_unclamped_target_.clear();
}

void Recorder::SetEePoses(std::vector<Pose> target, std::vector<Pose> achieved, std::vector<Pose> unclamped_target) {
  CheckPoseSeries("target", target, num_ticks_);
  CheckPoseSeries("achieved", achieved, num_ticks_);
  if (!unclamped_target.empty()) CheckPoseSeries("unclamped_target", unclamped_target, num_ticks_);
  ee_target_ = std::move(target);
  ee_achieved_ = std::move(achieved);
  ee_unclamped_target_ = std::move(unclamped_target);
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

  const auto row = static_cast<Eigen::Index>(num_ticks_);
  t_ns_[num_ticks_] = tick.t_ns;
  for (std::size_t j = 0; j < n; ++j) {
    const auto col = static_cast<Eigen::Index>(j);
    command_(row, col) = tick.command[j];
    follower_(row, col) = tick.follower[j];
    if (config_.record_leader) leader_(row, col) = tick.leader[j];
  }
  ++num_ticks_;
}

RunScores Recorder::Compute(double score_from_s) const {
  TB_THROW_UNLESS(std::isfinite(score_from_s) && score_from_s >= 0.0, "Recorder::Compute(): score_from_s is ",
                  score_from_s, "; expected a finite number of seconds >= 0");
  const std::span<const std::int64_t> all_t = time_ns();
  std::size_t first = 0;
  if (num_ticks_ > 0) {
    const auto from_ns = static_cast<double>(all_t.front()) + score_from_s * 1e9;
    while (first < num_ticks_ && static_cast<double>(all_t[first]) < from_ns) ++first;
  }
  TB_THROW_UNLESS(num_ticks_ - first >= 2, "Recorder::Compute(): ", num_ticks_ - first, " ticks left to score (",
                  num_ticks_, " recorded, score_from_s = ", score_from_s, " s); expected at least 2");
  const auto rows = static_cast<Eigen::Index>(num_ticks_ - first);
  const auto start = static_cast<Eigen::Index>(first);
  const std::span<const std::int64_t> t = all_t.subspan(first);
  const Eigen::MatrixXd cmd_rows = command_.middleRows(start, rows);
  const Eigen::MatrixXd fol_rows = follower_.middleRows(start, rows);
  const ScoringConfig& scoring = config_.scoring;
  RunScores scores;
  scores.score_from_s = score_from_s;
  scores.first_scored_tick = first;
  scores.num_ticks = t.size();
  scores.duration_s = static_cast<double>(t.back() - t.front()) * 1e-9;
  scores.cadence = ComputeCadence(t, config_.nominal_period_s, scoring.late_factor);

  const std::size_t n = config_.joints.size();
  std::vector<TrackingScores> command_tracking;
  ScoreTracking(t, cmd_rows, fol_rows, config_.joints, std::vector<bool>(n, true), scoring.lag, command_tracking,
                scores.aggregate_command_vs_follower);
  std::vector<TrackingScores> leader_tracking;
  std::vector<bool> leader_scored(n, false);
  for (std::size_t j = 0; j < n; ++j) leader_scored[j] = config_.record_leader && config_.joints[j].leader_omitted.empty();
  if (config_.record_leader) {
    const Eigen::MatrixXd leader_rows = leader_.middleRows(start, rows);
    scores.aggregate_leader_vs_follower.emplace();
    ScoreTracking(t, leader_rows, fol_rows, config_.joints, leader_scored, scoring.lag, leader_tracking,
                  *scores.aggregate_leader_vs_follower);
  }

  scores.joints.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    const JointSpec& spec = config_.joints[j];
    const std::span<const double> cmd = Column(cmd_rows, j);
    const std::span<const double> fol = Column(fol_rows, j);
    JointScores& joint = scores.joints[j];
    joint.name = spec.name;
    joint.command_vs_follower = command_tracking[j];
    if (leader_scored[j]) joint.leader_vs_follower = leader_tracking[j];
    if (config_.record_leader) joint.leader_omitted = spec.leader_omitted;
    joint.command_ldj = LogDimensionlessJerk(t, cmd, scoring.smoothness);
    joint.follower_ldj = LogDimensionlessJerk(t, fol, scoring.smoothness);
    joint.command_jumps = CountJumps(cmd, scoring.jump_threshold, spec.is_angle);
    joint.follower_jumps = CountJumps(fol, scoring.jump_threshold, spec.is_angle);
    joint.stalls = CountStalls(t, cmd, fol, scoring.stall, spec.is_angle);
  }

  if (!ee_target_.empty()) {
    const std::span<const Pose> achieved = std::span<const Pose>(ee_achieved_).subspan(first);
    scores.ee = ScorePoses(t, std::span<const Pose>(ee_target_).subspan(first), achieved, scoring.smoothness);
    if (!ee_unclamped_target_.empty()) {
      scores.ee_vs_unclamped_target =
          ScorePoses(t, std::span<const Pose>(ee_unclamped_target_).subspan(first), achieved, scoring.smoothness);
    }
  }
  return scores;
}

namespace {

PoseScores ScorePoses(std::span<const std::int64_t> t, std::span<const Pose> target, std::span<const Pose> achieved,
                      const SmoothnessConfig& smoothness) {
  PoseScores ee;
  ee.error = ComputePoseErrors(target, achieved);
  ee.target_ldj = LogDimensionlessJerk(t, Positions(target), smoothness);
  ee.achieved_ldj = LogDimensionlessJerk(t, Positions(achieved), smoothness);
  ee.target_max_step_mm = MaxStepMm(target);
  ee.achieved_max_step_mm = MaxStepMm(achieved);
  return ee;
}

}  // namespace

}  // namespace tb::scoring
