#pragma once

// `teleopbench tune`: tunes parameters of a scenario against sim by replaying it, with NLopt's optimisers.
//
//   teleopbench tune SCENARIO --param leader_joints.offset.elbow_flex=-0.5:0.5 --param ik-damping=1e-4:1e-1
//                    [--objective PATH] [--method bobyqa|neldermead|crs2|mlsl] [--budget N] [--workers K] [--seed S]
//
// A parameter is a live-tunable pipeline parameter NODE.PARAM (set with run's --set) or one of run's numeric flags
// by its name without "--" (ik-damping, device-delay, workspace-scale, ...). Each evaluation is one
// `teleopbench run SCENARIO --quiet ...` process with the candidate values; the objective (minimised) is a metric of
// its report.json by path, as a pass criterion names one (default: the leader-to-follower RMSE).
//
// Parallelism comes from the structure around NLopt, which calls its objective one point at a time: K workers, each
// an independent optimiser with budget / K evaluations, from its own start (worker 0 the middle of the box, the
// others seeded uniform draws; NLopt's random numbers are per thread, seeded seed + worker). The best of them wins.
// The result is the same bits for the same scenario, parameters, method, budget, workers and seed.
//
// Outputs (--out, default teleopbench-out/tune-<scenario>): best.json (the tuned parameters of a pipeline node, a
// parameter file `run --params NODE=best.json` loads; best.<node>.json when several nodes are tuned), best_args.txt
// (the run flags of the best point), history.csv (every evaluation), tune.json (the summary), and before/ and after/
// (the scenario's full run outputs, with plots, at its own values and at the best). Ctrl-C stops the evaluations and
// still writes all of this for the best point so far.

#include <cstdint>
#include <string>
#include <vector>

namespace CLI {
class App;
}  // namespace CLI

namespace tb::cli {

struct TuneOptions {
  std::string scenario;
  std::vector<std::string> params;  ///< "NAME=LO:HI"
  std::string objective = "scores.aggregate_leader_vs_follower.error.rmse";
  std::string method = "bobyqa";
  int budget = 60;
  int workers = 2;
  std::uint64_t seed = 1;
  std::string out;  ///< empty: teleopbench-out/tune-<scenario name>
};

/// Adds the `tune` subcommand to `app` (after `run`, whose flags a parameter may name).
void AddTuneCommand(CLI::App& app);

/// @throws UsageError for a bad parameter, method or objective; std::exception if the scenario cannot run at all.
void RunTune(const TuneOptions& options, const CLI::App& run_command);

}  // namespace tb::cli
