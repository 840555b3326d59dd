#pragma once

// Scenario files: a `teleopbench run` written down. A scenario is a YAML mapping whose keys are run's flags without
// the leading "--" (every flag has one), plus `name`, `description`, `pass` (the criteria, sim/loop/criteria.h) and
// `expect` (pass or fail: what `teleopbench test` requires of the run; a suite asserts that a bad set-up fails):
//
//   name: so101_joint_mirror
//   description: the real "bipu startled" recording through the joint mirror
//   stream: ../recordings/so101_bipu_startled.csv     # paths are relative to this file
//   duration: 10
//   device-offset: [elbow_flex=0.1]                   # a repeatable flag takes a list
//   video: true
//   pass:
//     - scores.aggregate_command_vs_follower.error.rmse < 0.01
//
// A flag given on the command line overrides the file's key; `set` and `params` (pipeline parameters) add up, the
// file's first, then the command line's. Paths (scene, pipeline, stream) are relative to the
// scenario's folder; `out` is relative to the working directory, as on the command line. `pipeline` may also be the
// pipeline itself, inline (a mapping). An unknown key is refused with the closest valid key; every error names the
// file, the line and the key.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "retarget/pipeline/settings_file.h"
#include "sim/loop/criteria.h"

namespace CLI {
class App;
}  // namespace CLI

namespace tb::cli {

/// The keys of a scenario that are not run's flags.
inline constexpr std::string_view kScenarioNameKey = "name", kScenarioDescriptionKey = "description",
                                  kScenarioPassKey = "pass", kScenarioExpectKey = "expect";

/// The scenario `teleopbench run` runs when it is given none.
inline constexpr std::string_view kDefaultScenario = "so101_joint_mirror";

struct Scenario {
  std::string path;         ///< the file, as resolved
  std::string name;         ///< `name`, or the file's stem
  std::string description;  ///< `description`, or empty
  std::vector<pipeline::Setting> flags;  ///< the keys that are run's flags, paths resolved
  std::vector<loop::Criterion> pass;
  bool expect_failure = false;  ///< `expect: fail`: the run must fail a criterion (for teleopbench test)
  std::string inline_pipeline;  ///< `pipeline` given as a mapping: its YAML text
};

/// Loads a scenario file, or a built-in scenario by name (scenarios/NAME.yaml in the data folder), checking each key
/// against `run_command`'s flags. @throws UsageError naming the file, line and key.
Scenario LoadScenario(std::string_view path_or_name, const CLI::App& run_command);

/// Gives `run_command`'s flags that the command line left out the scenario's values, through each flag's own
/// validation. @throws UsageError naming the file, line and key of a value the flag refuses.
void ApplyScenario(const Scenario& scenario, CLI::App& run_command);

}  // namespace tb::cli
