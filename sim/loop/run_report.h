#pragma once

// The outputs of one closed-loop run (issue 4): report.json (every metric, the configuration echoed, versions,
// warnings, fault counts), timeseries.csv (t, leader, command and follower per joint, EE errors) and the summary
// table printed at the end.

#include <filesystem>
#include <map>
#include <string>

#include "sim/loop/closed_loop.h"
#include "sim/scoring/recorder.h"

namespace tb::loop {

/// What the report echoes of the run's set-up besides the loop config (file paths, names, the CLI line).
using RunDescription = std::map<std::string, std::string>;

/// Writes report.json and timeseries.csv into `directory` (created if needed), each atomically (a temporary file
/// renamed into place). @throws std::exception naming the file on I/O failure.
void WriteRunOutputs(const std::filesystem::path& directory, const RunDescription& description,
                     const ClosedLoop& loop, const scoring::RunScores& scores);

/// The summary table: per joint RMSE / MAE / max / p95 (mrad), lag (ms, with its correlation), and the aggregate,
/// end-effector and fault lines.
std::string FormatSummary(const ClosedLoop& loop, const scoring::RunScores& scores);

}  // namespace tb::loop
