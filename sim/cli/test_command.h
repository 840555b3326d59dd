#pragma once

// `teleopbench test`: runs a suite of scenarios headless, in parallel, and reports them for CI.
//
//   teleopbench test tests/scenarios --jobs 2 --junit out/scenarios.xml
//   teleopbench test suite/ --shard 2/4             (the second of four deterministic slices)
//   teleopbench test --merge-junit all.xml shard1.xml shard2.xml ...
//
// Each scenario runs as its own `teleopbench run SCENARIO --out DIR/NAME` process (its own model, data and graph),
// at most --jobs at a time; its output goes to DIR/NAME.log. A scenario passes when the run exits 0, or, with
// `expect: fail`, when it fails a pass criterion (exit 3). The summary table names each failing criterion with its
// measured value; the JUnit file holds one testcase per scenario, the criteria as properties.

#include <string>
#include <vector>

namespace CLI {
class App;
}  // namespace CLI

namespace tb::cli {

struct TestOptions {
  std::vector<std::string> inputs;  ///< scenario files and folders (a folder's *.yaml, not its subfolders')
  std::string out = "teleopbench-out/test";
  std::string junit;                ///< JUnit XML to write; empty: none
  int jobs = 2;
  std::string shard;                ///< "I/N": the I-th of N slices (1-based); empty: all
  std::string filter = "*";         ///< a glob on scenario names
  bool list = false;                ///< print the selected scenario names and stop
  std::vector<std::string> merge_junit;  ///< OUT IN...: merge teleopbench JUnit files and stop
};

/// Adds the `test` subcommand to `app` (after `run`, whose flags scenarios are checked against).
void AddTestCommand(CLI::App& app);

/// Runs the suite. @throws CriteriaFailed when a scenario fails (after writing the reports); std::exception naming
///         what is wrong with the inputs.
void RunTests(const TestOptions& options, const CLI::App& run_command);

}  // namespace tb::cli
