#include "sim/loop/criteria.h"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "retarget/core/error.h"

namespace tb::loop {
namespace {

using json = nlohmann::json;

constexpr std::array<std::string_view, 6> kOperators = {"<=", ">=", "==", "!=", "<", ">"};  // two-char ones first

std::string_view Trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  return text;
}

bool IsMetricPath(std::string_view path) {
  return !path.empty() && path.find_first_of(" \t<>=!") == std::string_view::npos;
}

bool Holds(double value, std::string_view op, double threshold) {
  if (op == "<") return value < threshold;
  if (op == "<=") return value <= threshold;
  if (op == ">") return value > threshold;
  if (op == ">=") return value >= threshold;
  if (op == "==") return value == threshold;
  return value != threshold;
}

// The node at `path`, or null with `missing` saying which key was not found.
const json* Find(const json& report, std::string_view path, std::string& missing) {
  const json* node = &report;
  std::string walked;
  for (std::size_t start = 0; start <= path.size();) {
    const std::size_t dot = std::min(path.find('.', start), path.size());
    const std::string key(path.substr(start, dot - start));
    const json* next = nullptr;
    if (node->is_object() && node->contains(key)) {
      next = &(*node)[key];
    } else if (node->is_array()) {
      for (const json& item : *node) {
        if (item.is_object() && item.value("name", json()) == key) next = &item;
      }
    }
    if (next == nullptr) {
      missing = walked.empty() ? "'" + key + "'" : "'" + key + "' in '" + walked + "'";
      return nullptr;
    }
    node = next;
    walked += (walked.empty() ? "" : ".") + key;
    start = dot + 1;
  }
  return node;
}

json ParseReport(std::string_view report_json) {
  json report = json::parse(report_json.begin(), report_json.end(), nullptr, /*allow_exceptions=*/false);
  TB_THROW_UNLESS(!report.is_discarded(), "the report is not JSON");
  return report;
}

std::string Number(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.6g", value);
  return text;
}

}  // namespace

Criterion ParseCriterion(std::string_view text) {
  for (const std::string_view op : kOperators) {
    const std::size_t at = text.find(op);
    if (at == std::string_view::npos) continue;
    const std::string_view metric = Trim(text.substr(0, at));
    const std::string_view number = Trim(text.substr(at + op.size()));
    TB_THROW_UNLESS(IsMetricPath(metric), "criterion '", text,
                    "': expected METRIC OP NUMBER, e.g. scores.ee.position_mm.p95_abs < 10");
    double threshold = 0.0;
    const auto parsed = std::from_chars(number.data(), number.data() + number.size(), threshold);
    TB_THROW_UNLESS(!number.empty() && parsed.ec == std::errc() && parsed.ptr == number.data() + number.size() &&
                        std::isfinite(threshold),
                    "criterion '", text, "': '", number, "' is not a finite number");
    return Criterion{std::string(metric), std::string(op), threshold, std::string(Trim(text))};
  }
  TB_THROW("criterion '", text, "': no comparison; expected METRIC OP NUMBER with OP one of < <= > >= == !=");
}

void CheckMetricPath(std::string_view path, std::string_view what) {
  TB_THROW_UNLESS(IsMetricPath(path), what, " '", path,
                  "': expected a report.json path, e.g. scores.aggregate_command_vs_follower.error.rmse");
}

std::optional<double> ReadMetric(std::string_view report_json, std::string_view path) {
  const json report = ParseReport(report_json);
  std::string missing;
  const json* node = Find(report, path, missing);
  if (node == nullptr || !node->is_number()) return std::nullopt;
  return node->get<double>();
}

std::vector<CriterionResult> EvaluateCriteria(std::span<const Criterion> criteria, std::string_view report_json) {
  const json report = ParseReport(report_json);
  std::vector<CriterionResult> results;
  for (const Criterion& criterion : criteria) {
    CriterionResult result{criterion, std::nullopt, false, {}};
    std::string missing;
    const json* node = Find(report, criterion.metric, missing);
    if (node == nullptr) {
      result.verdict = criterion.metric + ": the report has no " + missing;
    } else if (!node->is_number()) {
      result.verdict = criterion.metric + " is " + (node->is_null() ? "null (not measured)" : node->dump()) +
                       ", not a number";
    } else {
      result.measured = node->get<double>();
      result.passed = Holds(*result.measured, criterion.op, criterion.threshold);
      result.verdict = criterion.metric + " = " + Number(*result.measured) + " (" + criterion.op + " " +
                       Number(criterion.threshold) + " required)";
    }
    results.push_back(std::move(result));
  }
  return results;
}

}  // namespace tb::loop
