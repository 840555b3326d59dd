#pragma once

// The plots of a closed-loop run, as PNG beside report.json, drawn by gnuplot (Debian's gnuplot-nox, its pngcairo
// terminal) from the run's own timeseries.csv:
//   plot_joints.png   per scored joint: leader, command and follower over time (deg), the joint's range as lines
//   plot_errors.png   per scored joint: command - follower (deg) over time, the ticks with events marked
//   plot_ee.png       end-effector position error (mm) and orientation error (deg) over time
//   plot_summary.png  per joint: RMSE and p95 of command - follower and of leader - follower (deg)

#include <array>
#include <filesystem>
#include <string_view>

#include "sim/loop/closed_loop.h"
#include "sim/scoring/recorder.h"

namespace tb::loop {

/// The plot files WriteRunPlots writes.
inline constexpr std::array<std::string_view, 4> kRunPlotFiles = {"plot_joints.png", "plot_errors.png",
                                                                   "plot_ee.png", "plot_summary.png"};

/// Draws the plots into `directory`, which must hold the run's timeseries.csv (WriteRunOutputs). Runs gnuplot as a
/// child process, the script on its stdin.
/// @throws std::exception if gnuplot is not installed (naming the package), or with gnuplot's first error line.
void WriteRunPlots(const std::filesystem::path& directory, const ClosedLoop& loop, const scoring::RunScores& scores);

}  // namespace tb::loop
