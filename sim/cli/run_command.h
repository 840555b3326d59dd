#pragma once

// `teleopbench run`: the closed loop. A leader stream (a recorded trace or a synthetic profile) feeds a pipeline,
// whose action drives the MuJoCo follower; the run is scored into report.json, timeseries.csv and a summary table.

#include <string>
#include <vector>

#include "sim/loop/closed_loop.h"

namespace CLI {
class App;
}  // namespace CLI

namespace tb::cli {

struct RunOptions {
  std::string scene = "scenes/so101_follower.xml";
  std::string preset = "kp998";
  /// "synthetic:<profile>" (upstream, step, chirp, sweep) or a trace file (.csv or .mcap).
  std::string stream = "synthetic:upstream";
  double gripper_scale = 0.01;  ///< CSV traces: multiplies the gripper column (LeRobot percent -> open fraction)
  std::string pipeline;         ///< empty: scenes/pipelines/so101_follower_<joint|task>.yaml
  std::string action = "joint";
  std::string gripper_input = "closedness";  ///< task mode: "closedness" ([0, 1]) or "signed" ([-1, 1])
  std::string out = "out/run";
  std::vector<std::string> device_offsets;  ///< "joint=rad"
  std::vector<std::string> actuator_offsets;
  std::vector<double> x_fl;                 ///< task mode: leader base in follower base, [x y z qx qy qz qw]
  loop::ClosedLoopConfig loop;
};

/// Adds the `run` subcommand to `app`.
void AddRunCommand(CLI::App& app);

/// Runs the closed loop and writes its outputs; prints the summary table to stdout.
/// @throws std::exception naming the scene, pipeline, stream or option that is wrong.
void RunClosedLoop(RunOptions options);

}  // namespace tb::cli
