#include "sim/cli/test_command.h"

#include <fnmatch.h>
#include <sys/wait.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "retarget/core/atomic_file.h"
#include "retarget/core/error.h"
#include "retarget/core/read_file.h"
#include "sim/cli/scenario.h"
#include "sim/cli/self_process.h"
#include "sim/cli/usage.h"
#include "sim/loop/run_html.h"

namespace tb::cli {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr int kMaxJobs = 256;

struct Case {
  std::string path;  // the scenario file
  std::string name;
  bool expect_failure = false;
  // After the run:
  int exit_code = -1;
  double wall_s = 0.0;
  bool passed = false;
  std::string message;               // why it failed; empty when it passed
  std::vector<std::pair<std::string, std::string>> properties;  // criterion -> verdict
};

// The scenario files named by `inputs`: a folder gives its *.yaml files, sorted (not those of its subfolders, which
// hold what the scenarios use: pipelines, traces).
std::vector<std::string> CollectFiles(const std::vector<std::string>& inputs) {
  std::vector<std::string> files;
  for (const std::string& input : inputs) {
    std::error_code error;
    if (fs::is_directory(input, error)) {
      std::vector<std::string> found;
      for (const auto& entry : fs::directory_iterator(input)) {
        if (entry.is_regular_file() && entry.path().extension() == ".yaml") found.push_back(entry.path().string());
      }
      TB_USAGE_UNLESS(!found.empty(), "test: folder '", input, "' holds no scenario (*.yaml)");
      std::sort(found.begin(), found.end());
      files.insert(files.end(), found.begin(), found.end());
    } else {
      files.push_back(input);  // a file, or a built-in name: LoadScenario resolves it or says why not
    }
  }
  TB_USAGE_UNLESS(!files.empty(), "test: give scenario files or folders");
  return files;
}

// "I/N" -> {I, N}, 1 <= I <= N.
std::pair<int, int> ParseShard(const std::string& text) {
  int index = 0, count = 0;
  char slash = 0;
  std::istringstream in(text);
  const bool parsed = static_cast<bool>(in >> index >> slash >> count) && in.peek() == EOF && slash == '/';
  TB_USAGE_UNLESS(parsed && count >= 1 && index >= 1 && index <= count, "test: --shard '", text,
                  "': expected I/N with 1 <= I <= N, e.g. 2/4");
  return {index, count};
}

// The cases to run: the files' scenarios whose names match the filter, then this shard's slice of them (every N-th,
// so that the union of all N shards is the whole selection, each scenario once).
std::vector<Case> SelectCases(const TestOptions& options, const CLI::App& run_command) {
  std::vector<Case> cases;
  for (const std::string& file : CollectFiles(options.inputs)) {
    const Scenario scenario = LoadScenario(file, run_command);
    if (::fnmatch(options.filter.c_str(), scenario.name.c_str(), 0) != 0) continue;
    for (const Case& other : cases) {
      TB_USAGE_UNLESS(other.name != scenario.name, "test: scenarios '", other.path, "' and '", scenario.path,
                      "' have the same name '", scenario.name, "' (their output folder)");
    }
    cases.push_back(Case{.path = scenario.path, .name = scenario.name, .expect_failure = scenario.expect_failure});
  }
  if (!options.shard.empty()) {
    const auto [index, count] = ParseShard(options.shard);
    std::vector<Case> slice;
    for (std::size_t i = 0; i < cases.size(); ++i) {
      if (static_cast<int>(i % static_cast<std::size_t>(count)) == index - 1) slice.push_back(std::move(cases[i]));
    }
    cases = std::move(slice);
  }
  return cases;
}

// Starts `teleopbench run CASE --out DIR/NAME` with its stdout and stderr in DIR/NAME.log.
pid_t Start(const Case& test, const fs::path& out) {
  const fs::path log = out / (test.name + ".log");
  fs::remove(log);  // the log of this run only
  return StartSelf({"run", test.path, "--out", (out / test.name).string()}, log);
}

// The last line of the run's log that says what went wrong (its error), or a fallback.
std::string LastErrorLine(const fs::path& log) {
  std::error_code error;
  if (!fs::is_regular_file(log, error)) return "no log";
  const std::string text = ReadRegularFile(log, kMaxTraceFileBytes, "test", "log");
  std::istringstream lines(text);
  std::string last;
  for (std::string line; std::getline(lines, line);) {
    if (line.starts_with("teleopbench: ")) last = line;
  }
  return last.empty() ? "see " + log.string() : last;
}

// Judges a finished case from its exit code and report.json.
void Judge(Case& test, const fs::path& out) {
  const fs::path report_path = out / test.name / "report.json";
  std::vector<std::string> failed_verdicts;
  std::error_code error;
  if (fs::is_regular_file(report_path, error)) {
    const json report = json::parse(ReadRegularFile(report_path, kMaxConfigFileBytes, "test", "report"), nullptr,
                                    /*allow_exceptions=*/false);
    if (report.is_object() && report.contains("criteria")) {
      for (const json& criterion : report["criteria"]) {
        const std::string verdict = criterion.value("verdict", "");
        const bool passed = criterion.value("passed", false);
        test.properties.emplace_back(criterion.value("criterion", ""), (passed ? "pass: " : "FAIL: ") + verdict);
        if (!passed) failed_verdicts.push_back(verdict);
      }
    }
  }
  if (test.exit_code == 0) {
    test.passed = !test.expect_failure;
    if (test.expect_failure) test.message = "expected a criterion to fail, but every criterion passed";
  } else if (test.exit_code == kExitCriteriaFailed) {
    test.passed = test.expect_failure;
    if (!test.passed) test.message = failed_verdicts.empty() ? "a criterion failed" : failed_verdicts.front();
  } else {
    test.message = "the run failed (exit " + std::to_string(test.exit_code) + "): " +
                   LastErrorLine(out / (test.name + ".log"));
  }
}

std::string Seconds(double s) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.3f", s);
  return text;
}

std::string JunitXml(const std::vector<Case>& cases, double wall_s) {
  const auto failures = std::count_if(cases.begin(), cases.end(), [](const Case& c) { return !c.passed; });
  std::ostringstream xml;
  xml << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites>\n<testsuite name=\"teleopbench\" tests=\""
      << cases.size() << "\" failures=\"" << failures << "\" errors=\"0\" time=\"" << Seconds(wall_s) << "\">\n";
  for (const Case& test : cases) {
    xml << "  <testcase classname=\"teleopbench.scenarios\" name=\"" << loop::EscapeMarkup(test.name) << "\" file=\""
        << loop::EscapeMarkup(test.path) << "\" time=\"" << Seconds(test.wall_s) << "\">\n    <properties>\n";
    xml << "      <property name=\"expect\" value=\"" << (test.expect_failure ? "fail" : "pass") << "\"/>\n";
    for (const auto& [criterion, verdict] : test.properties) {
      xml << "      <property name=\"" << loop::EscapeMarkup(criterion) << "\" value=\"" << loop::EscapeMarkup(verdict) << "\"/>\n";
    }
    xml << "    </properties>\n";
    if (!test.passed) xml << "    <failure message=\"" << loop::EscapeMarkup(test.message) << "\"/>\n";
    xml << "  </testcase>\n";
  }
  xml << "</testsuite>\n</testsuites>\n";
  return xml.str();
}

// Merges JUnit files this command wrote (one <testsuite> each) into one suite.
void MergeJunit(const std::vector<std::string>& files) {
  TB_USAGE_UNLESS(files.size() >= 2, "test: --merge-junit OUT IN...: give the output and at least one input");
  std::string cases;
  std::size_t tests = 0, failures = 0;
  double time_s = 0.0;
  for (std::size_t i = 1; i < files.size(); ++i) {
    const std::string text = ReadRegularFile(files[i], kMaxTraceFileBytes, "test: --merge-junit", "JUnit file");
    const std::size_t suite = text.find("<testsuite ");
    const std::size_t body = suite == std::string::npos ? suite : text.find(">\n", suite);
    const std::size_t end = text.rfind("</testsuite>");
    TB_USAGE_UNLESS(body != std::string::npos && end != std::string::npos && end > body, "test: --merge-junit: '",
                    files[i], "' is not a JUnit file that teleopbench test wrote");
    const std::string tag = text.substr(suite, body - suite);
    const auto attribute = [&](std::string_view name) {
      const std::size_t at = tag.find(std::string(name) + "=\"");
      return at == std::string::npos ? 0.0 : std::stod(tag.substr(at + name.size() + 2));
    };
    tests += static_cast<std::size_t>(attribute("tests"));
    failures += static_cast<std::size_t>(attribute("failures"));
    time_s += attribute("time");
    cases += text.substr(body + 2, end - body - 2);
  }
  std::ostringstream xml;
  xml << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites>\n<testsuite name=\"teleopbench\" tests=\"" << tests
      << "\" failures=\"" << failures << "\" errors=\"0\" time=\"" << Seconds(time_s) << "\">\n"
      << cases << "</testsuite>\n</testsuites>\n";
  WriteFileAtomically(files[0], xml.str(), "test: --merge-junit");
  std::fprintf(stderr, "teleopbench test: merged %zu files: %zu scenarios, %zu failed, into %s\n", files.size() - 1,
               tests, failures, files[0].c_str());
}

}  // namespace

void AddTestCommand(CLI::App& app) {
  auto options = std::make_shared<TestOptions>();
  CLI::App* command = app.add_subcommand("test", "Run a suite of scenarios headless and in parallel, for CI");
  command->add_option("scenarios", options->inputs, "Scenario files and folders (a folder's *.yaml files)");
  command->add_option("--out", options->out, "Folder for each scenario's outputs and log")->capture_default_str();
  command->add_option("--junit", options->junit, "Write a JUnit XML report here");
  command->add_option("--jobs", options->jobs, "Scenarios run at once")
      ->capture_default_str()
      ->check(InRange(1, kMaxJobs));
  command->add_option("--shard", options->shard, "I/N: run the I-th of N deterministic slices of the suite");
  command->add_option("--filter", options->filter, "Run the scenarios whose names match this glob")
      ->capture_default_str();
  command->add_flag("--list", options->list, "Print the selected scenarios' names and stop");
  command->add_option("--merge-junit", options->merge_junit, "OUT IN...: merge JUnit files of shards and stop")
      ->expected(2, kMaxJobs);
  const CLI::App* run_command = app.get_subcommand("run");
  command->callback([options, run_command] { RunTests(*options, *run_command); });
}

void RunTests(const TestOptions& options, const CLI::App& run_command) {
  if (!options.merge_junit.empty()) return MergeJunit(options.merge_junit);
  std::vector<Case> cases = SelectCases(options, run_command);
  if (options.list) {
    for (const Case& test : cases) std::printf("%s\n", test.name.c_str());
    return;
  }
  TB_USAGE_UNLESS(!cases.empty(), "test: no scenario matches --filter '", options.filter, "'",
                  options.shard.empty() ? "" : " in this --shard");
  CheckOutputIsNotAnInput("test", {"--out", options.out}, {}, /*output_is_folder=*/true);
  const fs::path out = options.out;
  std::error_code error;
  fs::create_directories(out, error);
  TB_THROW_UNLESS(!error, "test: cannot create --out '", options.out, "': ", error.message());

  const auto suite_start = Clock::now();
  std::map<pid_t, std::pair<std::size_t, Clock::time_point>> running;  // pid -> case, start
  std::size_t next = 0, done = 0;
  while (done < cases.size()) {
    while (next < cases.size() && static_cast<int>(running.size()) < options.jobs) {
      running[Start(cases[next], out)] = {next, Clock::now()};
      ++next;
    }
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      TB_THROW("test: waitpid: ", std::strerror(errno));
    }
    const auto found = running.find(pid);
    if (found == running.end()) continue;  // not one of ours
    Case& test = cases[found->second.first];
    test.wall_s = std::chrono::duration<double>(Clock::now() - found->second.second).count();
    test.exit_code = ExitCodeOf(status);
    running.erase(found);
    Judge(test, out);
    ++done;
    std::fprintf(stderr, "[%zu/%zu] %s %s (%.1f s)%s%s\n", done, cases.size(), test.passed ? "PASS" : "FAIL",
                 test.name.c_str(), test.wall_s, test.passed ? "" : ": ", test.message.c_str());
  }
  const double wall_s = std::chrono::duration<double>(Clock::now() - suite_start).count();

  std::size_t width = 8;
  for (const Case& test : cases) width = std::max(width, test.name.size());
  std::printf("%-*s  result  wall s  failing criterion (measured)\n", static_cast<int>(width), "scenario");
  std::size_t failed = 0;
  for (const Case& test : cases) {
    std::printf("%-*s  %-6s  %6.1f  %s\n", static_cast<int>(width), test.name.c_str(), test.passed ? "pass" : "FAIL",
                test.wall_s,
                test.passed ? (test.expect_failure ? "(failed as expected)" : "") : test.message.c_str());
    failed += test.passed ? 0 : 1;
  }
  std::printf("%zu scenarios, %zu passed, %zu failed, %.1f s with --jobs %d\n", cases.size(), cases.size() - failed,
              failed, wall_s, options.jobs);
  if (!options.junit.empty()) WriteFileAtomically(options.junit, JunitXml(cases, wall_s), "test: --junit");
  if (failed > 0) {
    throw CriteriaFailed(internal::Concat(failed, " of ", cases.size(), " scenarios failed (outputs and logs in ",
                                          options.out, ")"));
  }
}

}  // namespace tb::cli
