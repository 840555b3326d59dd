#include "sim/loop/run_report.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <sstream>

#include "retarget/core/atomic_file.h"
#include "retarget/core/error.h"
#include "sim/loop/run_plots.h"
#include "sim/mujoco/model.h"

namespace tb::loop {
namespace {

using nlohmann::json;

json ToJson(const scoring::ErrorStats& e) {
  return {{"num_samples", e.num_samples}, {"rmse", e.rmse}, {"mae", e.mae}, {"max_abs", e.max_abs},
          {"p95_abs", e.p95_abs}};
}

json ToJson(const scoring::LagEstimate& lag) {
  json out = {{"status", std::string(scoring::LagStatusName(lag.status))},
              {"peak_correlation", lag.peak_correlation},
              {"step_s", lag.step_s}};
  out["lag_s"] = lag.lag_s ? json(*lag.lag_s) : json(nullptr);
  return out;
}

json ToJson(const scoring::TrackingScores& t) {
  return {{"error", ToJson(t.error)}, {"lag", ToJson(t.lag)}, {"lag_compensated_rmse", t.lag_compensated_rmse}};
}

json Optional(const std::optional<double>& value) { return value ? json(*value) : json(nullptr); }

json ToJson(const scoring::PoseScores& ee) {
  return {{"position_mm", ToJson(ee.error.position_mm)},
          {"orientation_deg", ToJson(ee.error.orientation_deg)},
          {"target_ldj", Optional(ee.target_ldj)},
          {"achieved_ldj", Optional(ee.achieved_ldj)},
          {"target_max_step_mm", ee.target_max_step_mm},
          {"achieved_max_step_mm", ee.achieved_max_step_mm}};
}

json OptionalStats(const std::optional<scoring::ErrorStats>& stats) { return stats ? ToJson(*stats) : json(nullptr); }

// scores.hands.<hand>: keyed by finger so that criteria read scores.hands.right.fingertips.index....p95_abs and
// scores.hands.right.pinch.index.success_rate.
json ToJson(const scoring::HandScores& hand) {
  json fingertips = json::object();
  for (const scoring::FingertipScores& tip : hand.fingertips) {
    fingertips[tip.finger] = {{"link", tip.link},
                              {"follower_vs_target_mm", ToJson(tip.follower_vs_target_mm)},
                              {"command_vs_target_mm", ToJson(tip.command_vs_target_mm)},
                              {"follower_vs_command_mm", ToJson(tip.follower_vs_command_mm)}};
  }
  json pinch = json::object();
  for (const scoring::PinchScores& p : hand.pinches) {
    pinch[p.finger] = {{"human_ticks", p.human_ticks},
                       {"follower_ticks", p.follower_ticks},
                       {"success_rate", Optional(p.success_rate)},
                       {"follower_median_mm", Optional(p.follower_median_mm)},
                       {"follower_max_mm", Optional(p.follower_max_mm)}};
  }
  return {{"node", hand.node},
          {"scored_ticks", hand.scored_ticks},
          {"unsolved_ticks", hand.unsolved_ticks},
          {"fingertips", fingertips},
          {"all_fingertips_mm", OptionalStats(hand.all_fingertips_mm)},
          {"pinch_thresholds_mm",
           {{"human", hand.pinch_thresholds.human_m * 1e3}, {"follower", hand.pinch_thresholds.follower_m * 1e3}}},
          {"pinch", pinch}};
}

json ToJson(const scoring::RunScores& scores) {
  json joints = json::array();
  for (const scoring::JointScores& joint : scores.joints) {
    joints.push_back({{"name", joint.name},
                      {"command_vs_follower", ToJson(joint.command_vs_follower)},
                      {"leader_vs_follower", joint.leader_vs_follower ? ToJson(*joint.leader_vs_follower) : json()},
                      {"leader_omitted", joint.leader_omitted.empty() ? json() : json(joint.leader_omitted)},
                      {"command_ldj", Optional(joint.command_ldj)},
                      {"follower_ldj", Optional(joint.follower_ldj)},
                      {"command_jumps", joint.command_jumps},
                      {"follower_jumps", joint.follower_jumps},
                      {"stalls",
                       {{"count", joint.stalls.count},
                        {"stalled_intervals", joint.stalls.stalled_intervals},
                        {"longest_s", joint.stalls.longest_s}}}});
  }
  json out = {{"score_from_s", scores.score_from_s},
              {"first_scored_tick", scores.first_scored_tick},
              {"num_ticks", scores.num_ticks},
              {"duration_s", scores.duration_s},
              {"joints", joints},
              {"aggregate_command_vs_follower", ToJson(scores.aggregate_command_vs_follower)},
              {"aggregate_leader_vs_follower",
               scores.aggregate_leader_vs_follower ? ToJson(*scores.aggregate_leader_vs_follower) : json()}};
  if (scores.ee) out["ee"] = ToJson(*scores.ee);
  if (!scores.base.empty()) {
    // scores.base.<channel>: the ErrorStats of command - achieved (the channel's unit), its lag and the RMSE left
    // once the lag is taken out, as a joint's command_vs_follower but flat, so criteria read scores.base.vel_x.rmse.
    json base = json::object();
    for (std::size_t c = 0; c < scores.base.size(); ++c) {
      const scoring::TrackingScores& tracking = scores.base[c].command_vs_follower;
      json channel = ToJson(tracking.error);
      channel["unit"] = c < kBaseChannelUnits.size() ? std::string(kBaseChannelUnits[c]) : std::string();
      channel["lag"] = ToJson(tracking.lag);
      channel["lag_compensated_rmse"] = tracking.lag_compensated_rmse;
      base[scores.base[c].name] = std::move(channel);
    }
    out["base"] = std::move(base);
  }
  if (scores.ee_vs_unclamped_target) out["ee_vs_unclamped_target"] = ToJson(*scores.ee_vs_unclamped_target);
  if (!scores.hands.empty()) {
    json hands = json::object();
    for (const scoring::HandScores& hand : scores.hands) hands[hand.hand] = ToJson(hand);
    out["hands"] = std::move(hands);
  }
  const scoring::CadenceStats& c = scores.cadence;
  out["cadence"] = {{"num_intervals", c.num_intervals}, {"nominal_period_s", c.nominal_period_s},
                    {"mean_s", c.mean_s},               {"p95_s", c.p95_s},
                    {"max_s", c.max_s},                 {"min_s", c.min_s},
                    {"achieved_hz", c.achieved_hz},     {"late_intervals", c.late_intervals}};
  return out;
}

json ToJson(const FaultConfig& f) {
  json offsets = json::object();
  for (const auto& [joint, offset] : f.offsets) offsets[joint] = offset;
  json scales = json::object();
  for (const auto& [joint, scale] : f.scales) scales[joint] = scale;
  return {{"delay_s", f.delay_s},
          {"jitter_s", f.jitter_s},
          {"dropout_probability", f.dropout_probability},
          {"burst_probability", f.burst_probability},
          {"burst_length", f.burst_length},
          {"noise_stddev", f.noise_stddev},
          {"offsets", offsets},
          {"scales", scales},
          {"sign_flips", f.sign_flips},
          {"seed", f.seed}};
}

json ToJson(const FaultCounters& c) {
  return {{"pushed", c.pushed}, {"delivered", c.delivered}, {"dropped", c.dropped},
          {"overwritten", c.overwritten}, {"overflowed", c.overflowed}};
}

json StatsToJson(const ClosedLoopStats& s) {
  json warnings = json::object();
  for (std::size_t w = 0; w < s.mujoco_warnings.size(); ++w) {
    warnings[std::string(sim::StepWarnings::KindName(w))] = s.mujoco_warnings[w];
  }
  json statuses = json::object();
  for (int i = 0; i < 5; ++i) {
    statuses[std::string(devices::ReadStatusName(static_cast<devices::ReadStatus>(i)))] = s.device_statuses[i];
  }
  json limits = json::object();
  for (const JointLimitStats& limit : s.limits) {
    limits[limit.joint] = {{"ticks", limit.ticks_beyond},
                           {"max_excess_deg", limit.max_excess_rad * 180.0 / std::numbers::pi}};
  }
  return {{"ticks", s.ticks},
          {"placed_at_tick", s.placed_at_tick},
          {"substeps", s.substeps},
          {"timestep_s", s.timestep_s},
          {"device_read_statuses", statuses},
          {"device",
           {{"reads", s.device.reads},
            {"ok_reads", s.device.ok_reads},
            {"partial_reads", s.device.partial_reads},
            {"failed_reads", s.device.failed_reads},
            {"timeouts", s.device.timeouts},
            {"checksum_errors", s.device.checksum_errors},
            {"reconnects", s.device.reconnects}}},
          {"device_link", ToJson(s.device_link)},
          {"actuator_link", ToJson(s.actuator_link)},
          {"frames_to_graph", s.frames_to_graph},
          {"actions_applied", s.actions_applied},
          {"clamped_targets", s.clamped_targets},
          {"limit_excess", limits},
          {"world_contact_ticks", s.world_contact_ticks},
          {"missed_deadlines", s.missed_deadlines},
          {"max_lateness_ms", s.max_lateness_s * 1e3},
          {"non_finite_targets", s.non_finite_targets},
          {"ik_not_converged", s.ik_not_converged},
          {"ik_max_position_error_m", s.ik_max_position_error_m},
          {"ik_max_orientation_error_rad", s.ik_max_orientation_error_rad},
          {"mujoco_warnings", warnings}};
}

}  // namespace

std::string FingertipColumn(const scoring::HandSeries& hand, std::string_view finger) {
  return "fingertip_" + hand.hand + "_" + std::string(finger) + "_mm";
}

namespace {

// Appends a column of `ticks` values, value_at(k) for tick k (NaN: an empty cell). The column is filled here, so no
// reference into `columns` outlives an append that may move it.
template <typename ValueAt>
void AddColumn(Timeseries& columns, std::string name, std::size_t ticks, ValueAt value_at) {
  std::vector<double> values(ticks);
  for (std::size_t k = 0; k < ticks; ++k) values[k] = value_at(k);
  columns.push_back({std::move(name), std::move(values)});
}

constexpr double kEmptyCell = std::numeric_limits<double>::quiet_NaN();

}  // namespace

Timeseries RunTimeseries(const ClosedLoop& loop) {
  const scoring::Recorder& recorder = loop.recorder();
  const std::vector<std::string>& joints = loop.scored_joints();
  const bool has_leader = recorder.config().record_leader;
  const std::size_t ticks = recorder.num_ticks();
  const auto command = recorder.command();
  const auto follower = recorder.follower();
  const auto leader = recorder.leader();
  Timeseries columns;
  std::span<const std::int64_t> t_ns = recorder.time_ns();
  AddColumn(columns, "t_s", ticks, [&](std::size_t k) { return static_cast<double>(t_ns[k]) * 1e-9; });
  // A recorder's matrix column as a time-series column (rows are ticks).
  const auto add_matrix_column = [&](std::string name, const auto& matrix, Eigen::Index col) {
    AddColumn(columns, std::move(name), ticks,
              [&](std::size_t k) { return double{matrix(static_cast<Eigen::Index>(k), col)}; });
  };
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const auto col = static_cast<Eigen::Index>(j);
    if (has_leader) add_matrix_column("leader_" + joints[j], leader, col);
    add_matrix_column("command_" + joints[j], command, col);
    add_matrix_column("follower_" + joints[j], follower, col);
  }
  std::span<const Pose> target = recorder.ee_target();
  std::span<const Pose> achieved = recorder.ee_achieved();
  const scoring::Recorder* base = loop.base_recorder();
  if (base != nullptr) {
    // Base mode: commanded and achieved per channel (base frame; m/s, rad/s, m), then the base's world pose.
    for (std::size_t c = 0; c < kBaseChannels.size(); ++c) {
      const auto col = static_cast<Eigen::Index>(c);
      add_matrix_column("command_" + std::string(kBaseChannels[c]), base->command(), col);
      add_matrix_column("achieved_" + std::string(kBaseChannels[c]), base->follower(), col);
    }
    constexpr std::array<std::string_view, 3> kPoseColumns = {"base_x", "base_y", "base_yaw"};
    for (std::size_t i = 0; i < kPoseColumns.size(); ++i) {
      AddColumn(columns, std::string(kPoseColumns[i]), ticks,
                [&](std::size_t k) { return loop.base_pose()[k * 3 + i]; });
    }
  } else if (!loop.chain_joints().empty()) {
    // Empty cells when the run has an end-effector chain but no end-effector target was recorded.
    AddColumn(columns, "ee_position_error_mm", ticks, [&](std::size_t k) {
      return target.empty() ? kEmptyCell : scoring::PositionErrorMm(target[k], achieved[k]);
    });
    AddColumn(columns, "ee_orientation_error_deg", ticks, [&](std::size_t k) {
      return target.empty() ? kEmptyCell : scoring::OrientationErrorDeg(target[k], achieved[k]);
    });
  }
  // A robot hand: each fingertip's distance to its retargeting target (mm), empty on ticks with no target.
  const HandTracking& hands = loop.hand_tracking();
  for (std::size_t h = 0; h < hands.num_hands(); ++h) {
    const scoring::HandSeries& hand = hands.series(h);
    const std::size_t fingers = hand.fingers.size();
    for (std::size_t f = 0; f < fingers; ++f) {
      AddColumn(columns, FingertipColumn(hand, hand.fingers[f]), ticks, [&](std::size_t k) {
        const bool scored = hand.solved[k] != 0 && hand.follower_tips.size() >= (k + 1) * fingers * 3;
        if (!scored) return kEmptyCell;
        const std::size_t at = (k * fingers + f) * 3;
        const Eigen::Map<const Eigen::Vector3d> tip(hand.follower_tips.data() + at);
        const Eigen::Map<const Eigen::Vector3d> goal(hand.target.data() + at);
        return (tip - goal).norm() * 1e3;
      });
    }
  }
  std::span<const Pose> unclamped = recorder.ee_unclamped_target();
  if (!unclamped.empty()) {
    AddColumn(columns, "ee_unclamped_position_error_mm", ticks,
              [&](std::size_t k) { return scoring::PositionErrorMm(unclamped[k], achieved[k]); });
  }
  if (loop.config().action_mode == ActionMode::kTask) {
    AddColumn(columns, "ik_residual_mm", ticks, [&](std::size_t k) { return loop.ik_position_residual_m()[k] * 1e3; });
    AddColumn(columns, "ik_residual_deg", ticks, [&](std::size_t k) {
      return loop.ik_orientation_residual_rad()[k] * 180.0 / std::numbers::pi;
    });
  }
  AddColumn(columns, "events", ticks,
            [&](std::size_t k) { return static_cast<double>(static_cast<int>(loop.tick_events()[k])); });
  return columns;
}

std::string FormatTimeseriesCsv(const Timeseries& columns) {
  std::ostringstream out;
  out.precision(17);  // every double reads back as itself
  for (std::size_t c = 0; c < columns.size(); ++c) out << (c == 0 ? "" : ",") << columns[c].name;
  out << '\n';
  const std::size_t ticks = columns.empty() ? 0 : columns.front().values.size();
  for (std::size_t k = 0; k < ticks; ++k) {
    for (std::size_t c = 0; c < columns.size(); ++c) {
      if (c > 0) out << ',';
      if (!std::isnan(columns[c].values[k])) out << columns[c].values[k];
    }
    out << '\n';
  }
  return out.str();
}

namespace {

std::string Format(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), format, value);
  return buffer;
}

std::string LagCell(const scoring::LagEstimate& lag) {
  if (!lag.lag_s) return "   -  (" + std::string(scoring::LagStatusName(lag.status)) + ")";
  return Format("%6.1f", *lag.lag_s * 1e3) + Format(" (r %.2f)", lag.peak_correlation);
}

}  // namespace

RunOutputs MakeRunOutputs(const RunDescription& description, const ClosedLoop& loop, const scoring::RunScores& scores,
                          std::span<const Criterion> criteria, std::span<const ParameterChange> parameter_changes) {
  const ClosedLoopConfig& config = loop.config();
  json report;
  report["versions"] = {{"teleopbench", TB_VERSION}, {"mujoco", sim::MujocoVersion()}};
  json run = json::object();
  for (const auto& [key, value] : description) run[key] = value;
  run["duration_s"] = config.duration_s;
  run["control_rate_hz"] = config.control_rate_hz;
  run["action_mode"] = std::string(ActionModeName(config.action_mode));
  run["action_output"] = config.action_output;
  run["action_labels"] = loop.action_labels();
  run["scored_joints"] = loop.scored_joints();
  run["initial_pose"] = config.initial_pose;
  run["score_from_s"] = config.score_from_s;
  run["device_faults"] = ToJson(config.device_faults);
  run["actuator_faults"] = ToJson(config.actuator_faults);
  report["configuration"] = run;
  report["stats"] = StatsToJson(loop.stats());
  report["scores"] = ToJson(scores);
  if (!loop.hand_tracking().unscored().empty()) report["hands_not_scored"] = loop.hand_tracking().unscored();
  report["performance"] = {{"wall_time_s", loop.stats().wall_time_s},
                           {"ticks_per_second", loop.stats().wall_time_s > 0
                                                    ? static_cast<double>(loop.stats().ticks) / loop.stats().wall_time_s
                                                    : 0.0}};
  if (!parameter_changes.empty()) {
    json changes = json::array();
    for (const ParameterChange& change : parameter_changes) {
      changes.push_back({{"t_s", change.t_s},
                         {"source", change.source},
                         {"change", change.change},
                         {"applied", change.applied},
                         {"error", change.error}});
    }
    report["parameter_changes"] = std::move(changes);
  }
  RunOutputs outputs;
  if (!criteria.empty()) {
    // Evaluated on the report as it is written, so that a criterion's path is the path a reader sees.
    outputs.criteria = EvaluateCriteria(criteria, report.dump());
    json verdicts = json::array();
    for (const CriterionResult& result : outputs.criteria) {
      verdicts.push_back({{"criterion", result.criterion.text},
                          {"measured", result.measured ? json(*result.measured) : json()},
                          {"passed", result.passed},
                          {"verdict", result.verdict}});
    }
    report["criteria"] = std::move(verdicts);
    report["passed"] = outputs.passed();
  }
  outputs.report_json = report.dump(2) + "\n";
  outputs.timeseries = RunTimeseries(loop);
  return outputs;
}

void WriteRunOutputs(const std::filesystem::path& directory, const RunOutputs& outputs) {
  WriteFileAtomically(directory / kRunOutputFiles[0], outputs.report_json, "WriteRunOutputs()");
  WriteFileAtomically(directory / kRunOutputFiles[1], FormatTimeseriesCsv(outputs.timeseries), "WriteRunOutputs()");
}

bool IsRunOutputName(std::string_view name) {
  if (std::find(kRunOutputFiles.begin(), kRunOutputFiles.end(), name) != kRunOutputFiles.end()) return true;
  if (std::find(kRunPlotFiles.begin(), kRunPlotFiles.end(), name) != kRunPlotFiles.end()) return true;
  // frame_NNNNNN.png
  constexpr std::string_view kPrefix = "frame_", kSuffix = ".png";
  if (!name.starts_with(kPrefix) || !name.ends_with(kSuffix) || name.size() <= kPrefix.size() + kSuffix.size()) {
    return false;
  }
  const std::string_view digits = name.substr(kPrefix.size(), name.size() - kPrefix.size() - kSuffix.size());
  return std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; });
}

void CheckRunOutputFolder(const std::filesystem::path& directory, std::string_view flag) {
  std::error_code error;
  const std::filesystem::file_status status = std::filesystem::status(directory, error);
  if (!std::filesystem::exists(status)) return;
  TB_THROW_UNLESS(std::filesystem::is_directory(status), flag, " '", directory.string(),
                  "' exists and is not a folder");
  std::filesystem::directory_iterator it(directory, error);
  TB_THROW_UNLESS(!error, flag, " '", directory.string(), "': cannot list it: ", error.message());
  for (; it != std::filesystem::directory_iterator(); it.increment(error)) {
    TB_THROW_UNLESS(!error, flag, " '", directory.string(), "': cannot list it: ", error.message());
    const std::string name = it->path().filename().string();
    TB_THROW_UNLESS(IsRunOutputName(name), flag, " '", directory.string(), "' holds '", name,
                    "', which a run does not write; the outputs replace the folder as a whole, so name a new or "
                    "empty folder (or one an earlier run wrote)");
  }
}

std::string FormatSummary(const ClosedLoop& loop, const scoring::RunScores& scores) {
  std::ostringstream out;
  const ClosedLoopStats& s = loop.stats();
  const ClosedLoopConfig& config = loop.config();
  out << "initial pose " << config.initial_pose;
  if (config.initial_pose == "leader") {
    out << (s.placed_at_tick >= 0 ? " (placed at tick " + std::to_string(s.placed_at_tick) + ")" : " (never placed)");
  }
  out << "; scored from " << Format("%.3g", scores.score_from_s) << " s (" << scores.num_ticks << " of " << s.ticks
      << " ticks)\n";
  if (!scores.base.empty()) {
    // Base mode: no joint is scored; one row per channel of the root command, in its own unit.
    out << "base channel    command->achieved                         unit    lag ms (corr)\n"
        << "                rmse      mae       max       p95\n";
    for (std::size_t c = 0; c < scores.base.size(); ++c) {
      const scoring::TrackingScores& t = scores.base[c].command_vs_follower;
      char label[32];
      std::snprintf(label, sizeof(label), "%-14s", scores.base[c].name.c_str());
      char unit[16];
      std::snprintf(unit, sizeof(unit), "%-6s", c < kBaseChannelUnits.size() ? kBaseChannelUnits[c].data() : "");
      out << label << Format("%9.4f", t.error.rmse) << Format(" %9.4f", t.error.mae)
          << Format(" %9.4f", t.error.max_abs) << Format(" %9.4f", t.error.p95_abs) << "   " << unit << "  "
          << LagCell(t.lag) << '\n';
    }
    out << "ticks " << s.ticks << " x " << s.substeps << " substeps; frames to graph " << s.frames_to_graph
        << ", actions applied " << s.actions_applied << "; dropped device/actuator samples " << s.device_link.dropped
        << "/" << s.actuator_link.dropped << "; clamped targets " << s.clamped_targets << "; non-finite targets "
        << s.non_finite_targets << "; ticks touching the world " << s.world_contact_ticks;
    std::int64_t base_warnings = 0;
    for (std::int64_t w : s.mujoco_warnings) base_warnings += w;
    out << "; MuJoCo warnings " << base_warnings << "\n";
    return out.str();
  }
  const bool has_leader = scores.aggregate_leader_vs_follower.has_value();
  out << "joint           command->follower (mrad)             lag ms (corr)";
  if (has_leader) out << "      leader->follower";
  out << "   beyond range";
  out << "\n                rmse     mae      max      p95                         ";
  if (has_leader) out << "      rmse (mrad)     ";
  out << "   ticks  max deg\n";
  auto row = [&](const std::string& name, const scoring::TrackingScores& cmd,
                 const std::optional<scoring::TrackingScores>& leader, const JointLimitStats* limit) {
    char label[32];
    std::snprintf(label, sizeof(label), "%-14s", name.c_str());
    char lag[40];
    std::snprintf(lag, sizeof(lag), "%-22s", LagCell(cmd.lag).c_str());
    out << label << Format("%8.2f", cmd.error.rmse * 1e3) << Format(" %8.2f", cmd.error.mae * 1e3)
        << Format(" %8.2f", cmd.error.max_abs * 1e3) << Format(" %8.2f", cmd.error.p95_abs * 1e3) << "   " << lag;
    if (has_leader) out << "      " << (leader ? Format("%8.2f", leader->error.rmse * 1e3) : std::string("       -")) << "       ";
    if (limit != nullptr) {
      out << Format("   %5.0f", static_cast<double>(limit->ticks_beyond)) << Format("  %7.2f", limit->max_excess_rad * 180.0 / std::numbers::pi);
    }
    out << '\n';
  };
  for (std::size_t j = 0; j < scores.joints.size(); ++j) {
    const scoring::JointScores& joint = scores.joints[j];
    const JointLimitStats* limit = j < s.limits.size() ? &s.limits[j] : nullptr;
    row(joint.name, joint.command_vs_follower, joint.leader_vs_follower,
        config.action_mode == ActionMode::kJoint ? limit : nullptr);
  }
  row("aggregate", scores.aggregate_command_vs_follower, scores.aggregate_leader_vs_follower, nullptr);
  for (const scoring::JointScores& joint : scores.joints) {
    if (has_leader && !joint.leader_omitted.empty()) {
      out << "  (" << joint.name << ": leader not scored: " << joint.leader_omitted << ")\n";
    }
  }
  auto ee_line = [&](const char* label, const scoring::PoseScores& ee) {
    out << label << "position rmse " << Format("%.2f", ee.error.position_mm.rmse) << " mm (max "
        << Format("%.2f", ee.error.position_mm.max_abs) << "), orientation rmse "
        << Format("%.2f", ee.error.orientation_deg.rmse) << " deg (max "
        << Format("%.2f", ee.error.orientation_deg.max_abs) << ")\n";
  };
  if (scores.ee) ee_line("end effector:   ", *scores.ee);
  if (scores.ee_vs_unclamped_target) ee_line("  vs unclamped leader target: ", *scores.ee_vs_unclamped_target);
  for (const scoring::HandScores& hand : scores.hands) {
    out << "hand " << hand.hand << " (" << hand.node << "): " << hand.scored_ticks << " ticks solved, "
        << hand.unsolved_ticks << " not\n";
    if (hand.fingertips.empty()) continue;
    out << "  fingertip (mm)  follower->target      retargeting   tracking\n"
        << "                  rmse     p95     max  rmse          rmse\n";
    for (const scoring::FingertipScores& tip : hand.fingertips) {
      char label[32];
      std::snprintf(label, sizeof(label), "  %-14s", tip.finger.c_str());
      out << label << Format("%6.2f", tip.follower_vs_target_mm.rmse)
          << Format("  %6.2f", tip.follower_vs_target_mm.p95_abs)
          << Format("  %6.2f", tip.follower_vs_target_mm.max_abs) << Format("  %6.2f", tip.command_vs_target_mm.rmse)
          << Format("        %6.2f", tip.follower_vs_command_mm.rmse) << '\n';
    }
    for (const scoring::PinchScores& pinch : hand.pinches) {
      if (!pinch.success_rate) continue;
      out << "  pinch thumb-" << pinch.finger << ": " << Format("%.0f", 100.0 * *pinch.success_rate) << " % of "
          << pinch.human_ticks << " human pinch ticks (follower median " << Format("%.1f", *pinch.follower_median_mm)
          << " mm, under " << Format("%.0f", hand.pinch_thresholds.follower_m * 1e3) << " mm counts)\n";
    }
  }
  for (const std::string& why : loop.hand_tracking().unscored()) out << "  (not scored: " << why << ")\n";
  out << "ticks " << s.ticks << " x " << s.substeps << " substeps; frames to graph " << s.frames_to_graph
      << ", actions applied " << s.actions_applied << "; dropped device/actuator samples " << s.device_link.dropped
      << "/" << s.actuator_link.dropped << "; clamped targets " << s.clamped_targets << "; ticks touching the world "
      << s.world_contact_ticks;
  std::int64_t warnings = 0;
  for (std::int64_t w : s.mujoco_warnings) warnings += w;
  out << "; MuJoCo warnings " << warnings;
  if (config.action_mode == ActionMode::kTask) {
    out << "; IK not converged " << s.ik_not_converged << " (max residual "
        << Format("%.2f", s.ik_max_position_error_m * 1e3) << " mm)";
  }
  out << "\n";
  return out.str();
}

}  // namespace tb::loop
