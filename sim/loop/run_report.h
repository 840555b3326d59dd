#pragma once

// The outputs of one closed-loop run (issue 4): report.json (every metric, the configuration echoed, versions,
// warnings, fault counts), timeseries.csv (t, leader, command and follower per joint, EE errors) and the summary
// table printed at the end.

#include <algorithm>
#include <array>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sim/loop/closed_loop.h"
#include "sim/loop/criteria.h"
#include "sim/scoring/recorder.h"

namespace tb::loop {

/// What the report echoes of the run's set-up besides the loop config (file paths, names, the CLI line).
using RunDescription = std::map<std::string, std::string>;

/// The files a run writes into its output folder: these, and the frames frame_NNNNNN.png (RunCapture).
inline constexpr std::array<std::string_view, 4> kRunOutputFiles = {"report.json", "timeseries.csv", "video.mp4",
                                                                     "report.html"};

/// Whether `name` is a file a run writes into its output folder.
bool IsRunOutputName(std::string_view name);

/// Checks that `directory` can take a run's outputs: it does not exist yet, or it is a folder that holds only files a
/// run writes (IsRunOutputName), since the new outputs replace the folder as a whole (tb::PendingDirectory: the
/// caller writes everything into a temporary folder beside it and swaps it in, so that a reader never sees a new
/// report beside an old time series and a failed run leaves the previous outputs as they were). `flag` names it in
/// messages. @throws std::exception naming the folder and the first foreign entry otherwise.
void CheckRunOutputFolder(const std::filesystem::path& directory, std::string_view flag);

/// A live parameter change during a realtime run (the CLI's --stdin-params, --watch-params), for the report.
struct ParameterChange {
  double t_s = 0.0;     ///< wall time since the run started
  std::string source;   ///< "stdin" or the watched file
  std::string change;   ///< "NODE.PARAM=VALUE", or "NODE <- FILE"
  bool applied = false;
  std::string error;    ///< why it was refused
};

/// One column of timeseries.csv: its header and one value per tick, NaN where the file's cell is empty (a tick with
/// no end-effector or fingertip target).
struct TimeseriesColumn {
  std::string name;
  std::vector<double> values;
};

/// timeseries.csv's columns in the file's order: t_s, leader/command/follower per joint, then the mode's columns
/// (base channels and pose, end-effector errors, fingertips, IK residuals) and events (the tick's event bits).
using Timeseries = std::vector<TimeseriesColumn>;

/// A run's outputs in memory: report.json's text, timeseries.csv's columns and the verdict of each pass criterion.
/// The CLI writes them (WriteRunOutputs); the Python module's teleopbench.run() returns them.
struct RunOutputs {
  std::string report_json;
  Timeseries timeseries;
  std::vector<CriterionResult> criteria;
  bool passed() const {
    return std::all_of(criteria.begin(), criteria.end(), [](const CriterionResult& c) { return c.passed; });
  }
};

/// Builds report.json and the time series of a finished run. `criteria` are evaluated against the report and
/// written into it ("criteria": each with its measured value and verdict; "passed": all of them).
RunOutputs MakeRunOutputs(const RunDescription& description, const ClosedLoop& loop, const scoring::RunScores& scores,
                          std::span<const Criterion> criteria = {},
                          std::span<const ParameterChange> parameter_changes = {});

/// Writes report.json and timeseries.csv into `directory` (an existing folder: the run's pending output folder).
/// @throws std::exception naming the file on I/O failure.
void WriteRunOutputs(const std::filesystem::path& directory, const RunOutputs& outputs);

/// The columns of timeseries.csv from the run's recorders.
Timeseries RunTimeseries(const ClosedLoop& loop);

/// timeseries.csv's text: a header line, then one line per tick (17 significant digits; NaN is an empty cell).
std::string FormatTimeseriesCsv(const Timeseries& columns);

/// timeseries.csv's column of one fingertip's distance to its retargeting target: "fingertip_<hand>_<finger>_mm".
std::string FingertipColumn(const scoring::HandSeries& hand, std::string_view finger);

/// The summary table: per joint RMSE / MAE / max / p95 (mrad), lag (ms, with its correlation), and the aggregate,
/// end-effector and fault lines.
std::string FormatSummary(const ClosedLoop& loop, const scoring::RunScores& scores);

}  // namespace tb::loop
