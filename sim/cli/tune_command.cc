#include "sim/cli/tune_command.h"

#include <nlopt.h>
#include <signal.h>
#include <unistd.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <thread>

#include "retarget/core/atomic_file.h"
#include "retarget/core/error.h"
#include "retarget/core/read_file.h"
#include "sim/cli/progress_line.h"
#include "sim/cli/scenario.h"
#include "sim/cli/self_process.h"
#include "sim/cli/usage.h"
#include "sim/loop/criteria.h"

namespace tb::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr int kMaxBudget = 100'000;
constexpr int kMaxWorkers = 64;
// The objective NLopt sees for a run that produced no number: worse than any real metric, finite for BOBYQA's model.
constexpr double kFailedObjective = 1e10;

// Ctrl-C / SIGTERM while tuning: stop evaluating, keep the best so far.
std::atomic<bool> g_stop_requested{false};
void OnStopSignal(int /*signal*/) { g_stop_requested.store(true); }

struct Parameter {
  std::string name;  // NODE.PARAM, or a run flag without "--"
  double lower = 0.0, upper = 0.0;
  bool is_flag = false;
};

struct Method {
  std::string_view name;
  nlopt_algorithm algorithm;
};
constexpr std::array<Method, 4> kMethods = {{{"bobyqa", NLOPT_LN_BOBYQA},
                                             {"neldermead", NLOPT_LN_NELDERMEAD},
                                             {"crs2", NLOPT_GN_CRS2_LM},
                                             {"mlsl", NLOPT_G_MLSL_LDS}}};

// One evaluation, as history.csv keeps it.
struct Evaluation {
  int worker = 0;
  int index = 0;  // within the worker
  std::vector<double> x;
  double objective = kFailedObjective;
  bool ok = false;
  double wall_s = 0.0;
};

std::string Number(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.17g", value);
  return text;
}

std::vector<Parameter> ParseParameters(const std::vector<std::string>& items, const CLI::App& run_command) {
  TB_USAGE_UNLESS(!items.empty(), "tune: give at least one --param NAME=LO:HI");
  std::vector<Parameter> parameters;
  for (const std::string& item : items) {
    const std::size_t eq = item.find('=');
    const std::size_t colon = item.find(':', eq == std::string::npos ? 0 : eq);
    TB_USAGE_UNLESS(eq != std::string::npos && eq > 0 && colon != std::string::npos, "tune: --param '", item,
                    "': expected NAME=LO:HI, e.g. leader_joints.offset.elbow_flex=-0.5:0.5");
    Parameter parameter;
    parameter.name = item.substr(0, eq);
    const std::vector<std::pair<std::string, double>> bounds = ParseJointValues(
        {"lo=" + item.substr(eq + 1, colon - eq - 1), "hi=" + item.substr(colon + 1)}, "tune: --param '" + item + "'",
        "leader_joints.offset.elbow_flex=-0.5:0.5");
    parameter.lower = bounds[0].second;
    parameter.upper = bounds[1].second;
    TB_USAGE_UNLESS(parameter.lower < parameter.upper, "tune: --param '", item, "': LO must be below HI");
    parameter.is_flag = run_command.get_option_no_throw("--" + parameter.name) != nullptr;
    TB_USAGE_UNLESS(parameter.is_flag || parameter.name.find('.') != std::string::npos, "tune: --param '", item,
                    "': '", parameter.name, "' is neither a run flag nor a pipeline parameter NODE.PARAM");
    for (const Parameter& other : parameters) {
      TB_USAGE_UNLESS(other.name != parameter.name, "tune: --param '", parameter.name, "' is given twice");
    }
    parameters.push_back(std::move(parameter));
  }
  return parameters;
}

// The run flags that set `x`.
std::vector<std::string> FlagsFor(const std::vector<Parameter>& parameters, const std::vector<double>& x) {
  std::vector<std::string> flags;
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    if (parameters[i].is_flag) {
      flags.push_back("--" + parameters[i].name);
      flags.push_back(Number(x[i]));
    } else {
      flags.push_back("--set");
      flags.push_back(parameters[i].name + "=" + Number(x[i]));
    }
  }
  return flags;
}

// The objective of a finished run, read from its report.json; nullopt if the run left no number there.
std::optional<double> ReadObjective(const fs::path& report, const std::string& metric) {
  std::error_code error;
  if (!fs::is_regular_file(report, error)) return std::nullopt;
  return loop::ReadMetric(ReadRegularFile(report, kMaxConfigFileBytes, "tune", "report"), metric);
}

class Tuner {
 public:
  Tuner(const TuneOptions& options, std::vector<Parameter> parameters, std::string scenario, fs::path work)
      : options_(options), parameters_(std::move(parameters)), scenario_(std::move(scenario)),
        work_(std::move(work)) {}

  // Runs the scenario with `extra` flags into `folder`; the objective, or nullopt.
  std::optional<double> RunOnce(const std::vector<std::string>& extra, const fs::path& folder) const {
    std::vector<std::string> args = {"run", scenario_, "--quiet", "--out", folder.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const fs::path log = folder.string() + ".log";
    const int code = WaitForChild(StartSelf(args, log));
    if (code != 0 && code != kExitCriteriaFailed) return std::nullopt;  // the log (kept) says why
    std::error_code error;
    fs::remove(log, error);
    return ReadObjective(folder / "report.json", options_.objective);
  }

  // Runs every worker to its budget (or a stop request) and returns all evaluations, in (worker, index) order.
  std::vector<Evaluation> Run() {
    const int workers = options_.workers;
    fs::create_directories(work_ / "evals");
    std::vector<std::vector<Evaluation>> per_worker(static_cast<std::size_t>(workers));
    std::vector<std::thread> threads;
    for (int w = 0; w < workers; ++w) {
      const int budget = options_.budget / workers + (w < options_.budget % workers ? 1 : 0);
      threads.emplace_back([this, w, budget, &per_worker] {
        try {  // the CLI's catch site for this thread: the error is rethrown on the main thread after the join
          Work(w, budget, per_worker[static_cast<std::size_t>(w)]);
        } catch (...) {
          const std::lock_guard<std::mutex> lock(best_mutex_);
          if (!failure_) failure_ = std::current_exception();
          g_stop_requested.store(true);  // the other workers stop at their next evaluation
        }
      });
    }
    const auto start = Clock::now();
    while (done_.load() < options_.budget && !g_stop_requested.load() && running_.load() > 0) {
      ShowProgress(start, /*final=*/false);
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    for (std::thread& thread : threads) thread.join();
    std::error_code error;
    fs::remove(work_ / "evals", error);  // only if empty: the logs of failed evaluations stay, to be read
    ShowProgress(start, /*final=*/true);
    if (failure_) std::rethrow_exception(failure_);
    std::vector<Evaluation> all;
    for (std::vector<Evaluation>& evaluations : per_worker) {
      all.insert(all.end(), std::make_move_iterator(evaluations.begin()), std::make_move_iterator(evaluations.end()));
    }
    return all;
  }

 private:
  struct WorkerContext {
    Tuner* tuner;
    int worker;
    std::vector<Evaluation>* evaluations;
    nlopt_opt opt;
  };

  static double Objective(unsigned n, const double* x, double* /*gradient*/, void* data) {
    auto* context = static_cast<WorkerContext*>(data);
    Tuner& tuner = *context->tuner;
    if (g_stop_requested.load()) {
      nlopt_force_stop(context->opt);
      return kFailedObjective;
    }
    Evaluation evaluation{.worker = context->worker,
                          .index = static_cast<int>(context->evaluations->size()),
                          .x = std::vector<double>(x, x + n)};
    char name[32];
    std::snprintf(name, sizeof(name), "w%02d-%05d", evaluation.worker, evaluation.index);
    const auto start = Clock::now();
    // No capture in an evaluation, whatever the scenario asks: only the report is read (before/ and after/ keep it).
    std::vector<std::string> flags = {"--video=false", "--frames=false", "--plots=false"};
    const std::vector<std::string> values = FlagsFor(tuner.parameters_, evaluation.x);
    flags.insert(flags.end(), values.begin(), values.end());
    const std::optional<double> objective = tuner.RunOnce(flags, tuner.work_ / "evals" / name);
    evaluation.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
    evaluation.ok = objective.has_value() && std::isfinite(*objective);
    if (evaluation.ok) evaluation.objective = *objective;
    std::error_code error;
    fs::remove_all(tuner.work_ / "evals" / name, error);  // the outputs are re-made for the best point at the end
    {
      const std::lock_guard<std::mutex> lock(tuner.best_mutex_);
      if (evaluation.ok && evaluation.objective < tuner.best_) tuner.best_ = evaluation.objective;
    }
    ++tuner.done_;
    context->evaluations->push_back(std::move(evaluation));
    return context->evaluations->back().objective;
  }

  void Work(int worker, int budget, std::vector<Evaluation>& evaluations) {
    ++running_;
    struct Done {
      std::atomic<int>& running;
      ~Done() { --running; }
    } done{running_};
    if (budget > 0) {
      const unsigned n = static_cast<unsigned>(parameters_.size());
      nlopt_srand(options_.seed + static_cast<std::uint64_t>(worker));  // NLopt's generator is per thread
      const nlopt_algorithm algorithm =
          std::find_if(kMethods.begin(), kMethods.end(), [&](const Method& m) { return m.name == options_.method; })
              ->algorithm;
      nlopt_opt opt = nlopt_create(algorithm, n);
      std::vector<double> lower, upper, x(n), xtol(n);
      std::mt19937_64 random(options_.seed * 1'000'003 + static_cast<std::uint64_t>(worker));
      for (unsigned i = 0; i < n; ++i) {
        const Parameter& p = parameters_[i];
        lower.push_back(p.lower);
        upper.push_back(p.upper);
        // Worker 0 starts in the middle of the box; the others from seeded draws, so their searches differ.
        x[i] = worker == 0 ? 0.5 * (p.lower + p.upper)
                           : std::uniform_real_distribution<double>(p.lower, p.upper)(random);
        xtol[i] = 1e-4 * (p.upper - p.lower);
      }
      nlopt_set_lower_bounds(opt, lower.data());
      nlopt_set_upper_bounds(opt, upper.data());
      nlopt_set_maxeval(opt, budget);
      if (algorithm == NLOPT_GN_CRS2_LM) {
        // CRS2 evaluates its whole initial population (10 (n + 1) by default) whatever maxeval says: keep it within
        // the budget, so that --budget is the number of evaluations.
        nlopt_set_population(opt, static_cast<unsigned>(std::clamp(budget / 2, static_cast<int>(n) + 2,
                                                                   10 * static_cast<int>(n + 1))));
      }
      nlopt_set_xtol_abs(opt, xtol.data());
      nlopt_opt local = nullptr;
      if (algorithm == NLOPT_G_MLSL_LDS) {
        local = nlopt_create(NLOPT_LN_BOBYQA, n);
        nlopt_set_xtol_abs(local, xtol.data());
        nlopt_set_local_optimizer(opt, local);
      }
      WorkerContext context{this, worker, &evaluations, opt};
      nlopt_set_min_objective(opt, &Tuner::Objective, &context);
      double best = 0.0;
      nlopt_optimize(opt, x.data(), &best);  // its outcome is in the evaluations; a stop is not an error here
      if (local != nullptr) nlopt_destroy(local);
      nlopt_destroy(opt);
    }
  }

  // The shared progress line while searching (a terminal only); the final count on a line of its own, always.
  void ShowProgress(Clock::time_point start, bool final) {
    if (!final && !progress_.Due()) return;
    const int done = done_.load();
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    double best = 0.0;
    {
      const std::lock_guard<std::mutex> lock(best_mutex_);
      best = best_;
    }
    if (!final) {
      progress_.Show("tune: %d/%d evaluations, best %s %.6g, %.0f s, ETA %.0f s", done, options_.budget,
                     options_.objective.c_str(), best, elapsed,
                     ProgressLine::EtaSeconds(elapsed, static_cast<double>(done) / options_.budget));
      return;
    }
    progress_.Clear();
    std::fprintf(stderr, "tune: %d/%d evaluations, best %s %.6g, %.0f s\n", done, options_.budget,
                 options_.objective.c_str(), best, elapsed);
  }

  const TuneOptions& options_;
  std::vector<Parameter> parameters_;
  std::string scenario_;
  fs::path work_;
  std::atomic<int> done_{0};
  std::atomic<int> running_{0};
  mutable std::mutex best_mutex_;  // guards best_ and failure_
  double best_ = std::numeric_limits<double>::infinity();
  std::exception_ptr failure_;
  ProgressLine progress_;
};

std::string HistoryCsv(const std::vector<Parameter>& parameters, const std::vector<Evaluation>& evaluations) {
  std::ostringstream csv;
  csv << "worker,evaluation,objective,ok,wall_s";
  for (const Parameter& p : parameters) csv << "," << p.name;
  csv << "\n";
  for (const Evaluation& e : evaluations) {
    csv << e.worker << "," << e.index << "," << Number(e.objective) << "," << (e.ok ? 1 : 0) << "," << e.wall_s;
    for (const double v : e.x) csv << "," << Number(v);
    csv << "\n";
  }
  return csv.str();
}

// Restores the signal handlers it replaced when it goes.
class StopOnSignals {
 public:
  StopOnSignals() {
    g_stop_requested.store(false);
    struct sigaction action {};
    action.sa_handler = &OnStopSignal;
    sigemptyset(&action.sa_mask);
    ::sigaction(SIGINT, &action, &old_int_);
    ::sigaction(SIGTERM, &action, &old_term_);
  }
  ~StopOnSignals() {
    ::sigaction(SIGINT, &old_int_, nullptr);
    ::sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopOnSignals(const StopOnSignals&) = delete;
  StopOnSignals& operator=(const StopOnSignals&) = delete;

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

}  // namespace

void AddTuneCommand(CLI::App& app) {
  auto options = std::make_shared<TuneOptions>();
  CLI::App* command = app.add_subcommand("tune", "Tune pipeline parameters or run flags of a scenario against sim");
  command->add_option("scenario", options->scenario, "Scenario file or built-in name")->required();
  command->add_option("--param", options->params,
                      "NAME=LO:HI: a pipeline parameter NODE.PARAM or a run flag without '--' (repeatable)")
      ->required();
  command->add_option("--objective", options->objective, "The report.json metric to minimise")->capture_default_str();
  command->add_option("--method", options->method, "bobyqa, neldermead (local), crs2 or mlsl (global)")
      ->capture_default_str();
  command->add_option("--budget", options->budget, "Evaluations in all")->capture_default_str()->check(
      InRange(1, kMaxBudget));
  command->add_option("--workers", options->workers, "Optimisers run at once, each with its own start")
      ->capture_default_str()
      ->check(InRange(1, kMaxWorkers));
  command->add_option("--seed", options->seed, "Seed of the start points and of NLopt's random numbers")
      ->capture_default_str()
      ->check(InRange(0, 4'294'967'295.0));
  command->add_option("--out", options->out, "Output folder (default teleopbench-out/tune-<scenario name>)");
  const CLI::App* run_command = app.get_subcommand("run");
  command->callback([options, run_command] { RunTune(*options, *run_command); });
}

void RunTune(const TuneOptions& options, const CLI::App& run_command) {
  TB_USAGE_UNLESS(std::any_of(kMethods.begin(), kMethods.end(), [&](const Method& m) { return m.name == options.method; }),
                  "tune: --method must be one of [bobyqa, neldermead, crs2, mlsl], got '", options.method, "'");
  ParseFlagValue("tune: --objective", [&] { loop::CheckMetricPath(options.objective, "the path"); });
  const std::vector<Parameter> parameters = ParseParameters(options.params, run_command);
  const Scenario scenario = LoadScenario(options.scenario, run_command);
  const std::string out_path = options.out.empty() ? "teleopbench-out/tune-" + scenario.name : options.out;
  CheckOutputIsNotAnInput("tune", {"--out", out_path}, {{"SCENARIO", scenario.path}}, /*output_is_folder=*/true);
  std::error_code error;
  TB_USAGE_UNLESS(!fs::exists(out_path, error) || fs::is_empty(out_path, error) ||
                      fs::exists(fs::path(out_path) / "tune.json", error),
                  "tune: --out '", out_path, "' holds files that are not a tune's outputs; name another folder");

  PendingDirectory out(out_path, "tune: --out");
  Tuner tuner(options, parameters, scenario.path, out.temporary());
  const std::optional<double> before =
      tuner.RunOnce({"--plots=true"}, out.temporary() / "before");
  TB_THROW_UNLESS(before.has_value(), "tune: the scenario '", scenario.path, "' does not run or its report has no ",
                  options.objective, "; see ", (out.temporary() / "before.log").string());

  std::vector<Evaluation> evaluations;
  const auto search_start = Clock::now();
  {
    const StopOnSignals stop;
    evaluations = tuner.Run();
  }
  const double search_wall_s = std::chrono::duration<double>(Clock::now() - search_start).count();
  const bool stopped = g_stop_requested.load();
  const auto best = std::min_element(evaluations.begin(), evaluations.end(), [](const Evaluation& a, const Evaluation& b) {
    return a.objective < b.objective;  // ties: the first in (worker, index) order
  });
  TB_THROW_UNLESS(best != evaluations.end() && best->ok, "tune: no evaluation produced ", options.objective,
                  stopped ? " before the stop" : "");
  const std::vector<std::string> best_flags = FlagsFor(parameters, best->x);
  std::vector<std::string> after_flags = best_flags;
  after_flags.push_back("--plots=true");
  const std::optional<double> after = tuner.RunOnce(after_flags, out.temporary() / "after");

  // best.json per tuned node: the parameter file `run --params NODE=FILE` loads.
  std::map<std::string, nlohmann::json> by_node;
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    if (parameters[i].is_flag) continue;
    const std::size_t dot = parameters[i].name.find('.');
    by_node[parameters[i].name.substr(0, dot)][parameters[i].name.substr(dot + 1)] = best->x[i];
  }
  for (const auto& [node, values] : by_node) {
    WriteFileAtomically(out.temporary() / (by_node.size() == 1 ? "best.json" : "best." + node + ".json"),
                        values.dump(2) + "\n", "tune");
  }
  std::string args;
  for (const std::string& flag : best_flags) args += (args.empty() ? "" : " ") + flag;
  WriteFileAtomically(out.temporary() / "best_args.txt", args + "\n", "tune");
  WriteFileAtomically(out.temporary() / "history.csv", HistoryCsv(parameters, evaluations), "tune");

  nlohmann::json summary = {{"scenario", scenario.path},
                             {"objective", options.objective},
                             {"method", options.method},
                             {"budget", options.budget},
                             {"workers", options.workers},
                             {"seed", options.seed},
                             {"evaluations", evaluations.size()},
                             {"search_wall_s", search_wall_s},
                             {"evaluations_per_s", static_cast<double>(evaluations.size()) / search_wall_s},
                             {"stopped", stopped},
                             {"before", *before},
                             {"after", after ? nlohmann::json(*after) : nlohmann::json()}};
  nlohmann::json& best_values = summary["best"] = nlohmann::json::object();
  for (std::size_t i = 0; i < parameters.size(); ++i) best_values[parameters[i].name] = best->x[i];
  WriteFileAtomically(out.temporary() / "tune.json", summary.dump(2) + "\n", "tune");
  out.Commit();

  std::printf("parameter%*s  best\n", 30, "");
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    std::printf("%-39s  %.6g   (in [%g, %g])\n", parameters[i].name.c_str(), best->x[i], parameters[i].lower,
                parameters[i].upper);
  }
  std::printf("%s: %.6g before, %.6g after (%zu evaluations%s); wrote %s\n", options.objective.c_str(), *before,
              after.value_or(best->objective), evaluations.size(), stopped ? ", stopped early" : "", out_path.c_str());
}

}  // namespace tb::cli
