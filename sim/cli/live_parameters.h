#pragma once

// Live parameter changes during a `run --realtime`: `set NODE.PARAM VALUE` lines on stdin (--stdin-params) and
// parameter files watched for changes (--watch-params NODE=FILE). They are applied from their own thread through
// ParameterState's thread-safe Set, so each takes effect at the next frame boundary (retarget/graph/
// parameter_state.h), and every change — applied or refused, and why — is logged for the run's report.

#include <atomic>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "retarget/graph/graph.h"
#include "sim/loop/run_report.h"

namespace tb::cli {

/// Requests `value` ("0.1", "true" or "false") for the pipeline parameter `name` ("NODE.PARAM"): the one parser of
/// run's --set and of the live `set` lines. Thread-safe as ParameterState::Set. @throws std::exception naming what
/// is wrong: no '.', no such node, a node without parameters, a value that is not a number or true/false, or one
/// the parameter refuses.
void SetPipelineParameter(retarget::Graph& graph, std::string_view name, std::string_view value);

class LiveParameters {
 public:
  struct WatchedFile {
    std::string node;
    std::filesystem::path path;
  };

  /// Starts the thread. `graph` must outlive this object; the nodes named must have parameters.
  /// @throws UsageError naming a node that has no live-tunable parameters.
  LiveParameters(retarget::Graph& graph, bool read_stdin, std::vector<WatchedFile> files);
  /// Stops and joins the thread.
  ~LiveParameters();
  LiveParameters(const LiveParameters&) = delete;
  LiveParameters& operator=(const LiveParameters&) = delete;

  /// Stops watching; returns every change seen, in order (t_s from the object's construction: make it just before
  /// the loop starts).
  std::vector<loop::ParameterChange> Stop();

 private:
  void Watch();
  void ApplyLine(const std::string& line);
  void Log(loop::ParameterChange change);

  retarget::Graph& graph_;
  bool read_stdin_;
  std::vector<WatchedFile> files_;
  std::vector<std::filesystem::file_time_type> seen_;  // per file: the modification time last loaded
  std::chrono::steady_clock::time_point start_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;  // guards changes_
  std::vector<loop::ParameterChange> changes_;
  std::thread thread_;
};

}  // namespace tb::cli
