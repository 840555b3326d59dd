#pragma once

// Pass criteria of a scenario: thresholds on report.json metrics, named by their path in the report.
//
//   scores.aggregate_command_vs_follower.error.rmse < 0.01      (rad)
//   scores.joints.wrist_flex.command_vs_follower.lag.lag_s <= 0.06
//   stats.limit_excess.wrist_flex.ticks == 0
//
// A path is keys separated by '.'; in a list of objects (scores.joints) a key selects the element whose "name" is
// that key. The operators are < <= > >= == !=; the threshold is a number. A metric that the report does not hold, or
// that is not a number (a lag whose status says it could not be measured is null), fails its criterion: a criterion
// never passes for want of a value.

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace tb::loop {

struct Criterion {
  std::string metric;  ///< the report.json path
  std::string op;      ///< one of < <= > >= == !=
  double threshold = 0.0;
  std::string text;  ///< as written, for messages
};

/// Parses "PATH OP NUMBER". @throws std::exception naming the text and what is wrong.
Criterion ParseCriterion(std::string_view text);

/// Checks that `path` is a metric path (non-empty, no blanks or operators). @throws std::exception naming `what`.
void CheckMetricPath(std::string_view path, std::string_view what);

/// The number at `path` in the report (report.json's text), or nullopt if it holds none there (missing, null, not a
/// number): what a criterion on that path measures. @throws std::exception if `report_json` is not JSON.
std::optional<double> ReadMetric(std::string_view report_json, std::string_view path);

struct CriterionResult {
  Criterion criterion;
  std::optional<double> measured;  ///< empty: the report has no number there
  bool passed = false;
  std::string verdict;  ///< "scores...rmse = 0.0123 (< 0.01 required)" or why there is no value
};

/// Evaluates each criterion against the report (report.json's text).
/// @throws std::exception if `report_json` is not JSON.
std::vector<CriterionResult> EvaluateCriteria(std::span<const Criterion> criteria, std::string_view report_json);

}  // namespace tb::loop
