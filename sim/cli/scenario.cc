#include "sim/cli/scenario.h"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cctype>
#include <numeric>

#include "retarget/core/error.h"
#include "sim/cli/data_files.h"
#include "sim/cli/usage.h"

namespace tb::cli {
namespace {

namespace fs = std::filesystem;

// Edit distance (insertions, deletions, substitutions), for "did you mean".
std::size_t Distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  std::iota(row.begin(), row.end(), std::size_t{0});
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

// Every key a scenario may hold: run's long flag names without "--", and the scenario's own keys.
std::vector<std::string> ValidKeys(const CLI::App& run_command) {
  std::vector<std::string> keys = {std::string(kScenarioNameKey), std::string(kScenarioDescriptionKey),
                                   std::string(kScenarioPassKey), std::string(kScenarioExpectKey)};
  for (const CLI::Option* option : run_command.get_options()) {
    for (const std::string& name : option->get_lnames()) {
      if (name != "help") keys.push_back(name);
    }
  }
  return keys;
}

}  // namespace

Scenario LoadScenario(std::string_view path_or_name, const CLI::App& run_command) {
  Scenario scenario;
  scenario.path = ResolveDataPath(path_or_name, DataKind::kScenario);
  const pipeline::SettingsFile file =
      ParseFlagValue("teleopbench run: SCENARIO", [&] { return pipeline::ReadSettingsFile(scenario.path); });
  const fs::path folder = fs::path(scenario.path).parent_path();
  scenario.name = fs::path(scenario.path).stem().string();
  const std::vector<std::string> keys = ValidKeys(run_command);
  for (const pipeline::Setting& setting : file.settings) {
    const std::string where = file.source + ":" + std::to_string(setting.line) + ": key '" + setting.key + "'";
    if (std::find(keys.begin(), keys.end(), setting.key) == keys.end()) {
      const auto closest = std::min_element(keys.begin(), keys.end(), [&](const std::string& a, const std::string& b) {
        return Distance(setting.key, a) < Distance(setting.key, b);
      });
      throw UsageError(where + " is not a scenario key; did you mean '" + *closest + "'? (the keys are run's flags "
                       "without '--', and name, description, pass, expect)");
    }
    const auto single = [&] {
      TB_USAGE_UNLESS(!setting.is_list && setting.block.empty() && setting.values.size() == 1, where,
                      ": expected one value");
      return setting.values.front();
    };
    if (setting.key == kScenarioNameKey) {
      scenario.name = single();
      const bool plain = !scenario.name.empty() && std::all_of(scenario.name.begin(), scenario.name.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '-';
      });
      TB_USAGE_UNLESS(plain, where, ": '", scenario.name,
                      "' is not a name (letters, digits, '_' and '-'; it names the output folder)");
    } else if (setting.key == kScenarioDescriptionKey) {
      scenario.description = single();
    } else if (setting.key == kScenarioExpectKey) {
      const std::string expect = single();
      TB_USAGE_UNLESS(expect == "pass" || expect == "fail", where, ": expected pass or fail, got '", expect, "'");
      scenario.expect_failure = expect == "fail";
    } else if (setting.key == kScenarioPassKey) {
      TB_USAGE_UNLESS(setting.block.empty(), where, ": expected a list of criteria, e.g. [\"stats.clamped_targets == 0\"]");
      for (const std::string& text : setting.values) {
        scenario.pass.push_back(ParseFlagValue(where, [&] { return loop::ParseCriterion(text); }));
      }
    } else if (setting.key == "pipeline" && !setting.block.empty()) {
      scenario.inline_pipeline = setting.block;
    } else {
      TB_USAGE_UNLESS(setting.block.empty(), where, ": expected a value or a list of values, got a mapping");
      pipeline::Setting flag = setting;
      for (std::string& value : flag.values) {
        if (flag.key == "scene") value = ResolveDataPath(value, DataKind::kScene, folder);
        if (flag.key == "pipeline") value = ResolveDataPath(value, DataKind::kPipeline, folder);
        if (flag.key == "stream") value = ResolveStreamPath(value, where, folder);
        if (flag.key == "calibration") value = ResolveDataPath(value, DataKind::kScenario, folder);
      }
      scenario.flags.push_back(std::move(flag));
    }
  }
  return scenario;
}

void ApplyScenario(const Scenario& scenario, CLI::App& run_command) {
  for (const pipeline::Setting& setting : scenario.flags) {
    CLI::Option* option = run_command.get_option_no_throw("--" + setting.key);
    TB_DEMAND(option != nullptr);  // LoadScenario checked the key against the same command
    // The command line overrides the file, except for the parameter settings, which add up: the file's first, then
    // the command line's (a later value of one parameter wins), so `tune --param` keeps the scenario's other --set.
    const bool accumulates = setting.key == "set" || setting.key == "params";
    if (option->count() > 0 && !accumulates) continue;
    const std::string where = scenario.path + ":" + std::to_string(setting.line) + ": key '" + setting.key + "'";
    try {  // the CLI is a catch site: CLI11's validation message gains the file, line and key
      const std::vector<std::string> given = option->results();
      option->clear();
      option->add_result(setting.values);
      if (!given.empty()) option->add_result(given);
      option->run_callback();
    } catch (const CLI::Error& error) {
      throw UsageError(where + ": " + error.what());
    }
  }
}

}  // namespace tb::cli
