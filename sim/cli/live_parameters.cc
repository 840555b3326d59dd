#include "sim/cli/live_parameters.h"

#include <poll.h>
#include <unistd.h>

#include <sstream>

#include "retarget/core/error.h"
#include "retarget/graph/parameter_state.h"
#include "retarget/pipeline/parameter_file.h"
#include "sim/cli/usage.h"

namespace tb::cli {
namespace {

constexpr int kPollMs = 50;
constexpr std::size_t kMaxLineBytes = 4096;

}  // namespace

void SetPipelineParameter(retarget::Graph& graph, std::string_view name, std::string_view value) {
  const std::size_t dot = name.find('.');
  TB_THROW_UNLESS(dot != std::string_view::npos && dot > 0 && dot + 1 < name.size(), "'", name,
                  "' is not NODE.PARAM");
  const std::string node(name.substr(0, dot));
  retarget::ParameterState* state = graph.FindNode(node).parameter_state();
  TB_THROW_UNLESS(state != nullptr, "node '", node, "' has no live-tunable parameters");
  retarget::ParameterValue parsed;
  if (value == "true" || value == "false") {
    parsed = value == "true";
  } else {
    parsed = ParseJointValues({"value=" + std::string(value)}, std::string(name), "leader_joints.offset.elbow_flex=0.1")
                 .front()
                 .second;
  }
  state->Set(name.substr(dot + 1), parsed);
}

LiveParameters::LiveParameters(retarget::Graph& graph, bool read_stdin, std::vector<WatchedFile> files)
    : graph_(graph), read_stdin_(read_stdin), files_(std::move(files)), start_(std::chrono::steady_clock::now()) {
  for (const WatchedFile& file : files_) {
    const retarget::ParameterState* state =
        ParseFlagValue("teleopbench run: --watch-params '" + file.node + "=" + file.path.string() + "'",
                       [&] { return graph_.FindNode(file.node).parameter_state(); });
    TB_USAGE_UNLESS(state != nullptr, "teleopbench run: --watch-params: node '", file.node,
                    "' has no live-tunable parameters");
    std::error_code error;
    seen_.push_back(std::filesystem::last_write_time(file.path, error));  // changes from now on
  }
  thread_ = std::thread([this] { Watch(); });
}

LiveParameters::~LiveParameters() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

std::vector<loop::ParameterChange> LiveParameters::Stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
  const std::lock_guard<std::mutex> lock(mutex_);
  return changes_;
}

void LiveParameters::Log(loop::ParameterChange change) {
  change.t_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (!change.applied) std::fprintf(stderr, "teleopbench run: %s: %s\n", change.change.c_str(), change.error.c_str());
  const std::lock_guard<std::mutex> lock(mutex_);
  changes_.push_back(std::move(change));
}

void LiveParameters::ApplyLine(const std::string& line) {
  std::istringstream words(line);
  std::string verb, name, value;
  words >> verb >> name >> value;
  if (verb.empty()) return;  // a blank line
  loop::ParameterChange change{.source = "stdin", .change = name + "=" + value};
  std::string rest;
  if (verb != "set" || name.find('.') == std::string::npos || value.empty() || (words >> rest)) {
    change.change = line;
    change.error = "expected 'set NODE.PARAM VALUE'";
    return Log(std::move(change));
  }
  try {  // this thread is the CLI's catch site for a bad line: it is refused and logged, the run goes on
    SetPipelineParameter(graph_, name, value);
    change.applied = true;
  } catch (const std::exception& error) {
    change.error = error.what();
  }
  Log(std::move(change));
}

void LiveParameters::Watch() {
  std::string line;
  bool stdin_open = read_stdin_;
  while (!stop_.load()) {
    if (stdin_open) {
      pollfd input{STDIN_FILENO, POLLIN, 0};
      if (::poll(&input, 1, kPollMs) > 0) {
        char c = 0;
        const ssize_t n = ::read(STDIN_FILENO, &c, 1);
        if (n <= 0) {
          stdin_open = false;  // end of input: nothing more will come
        } else if (c == '\n') {
          ApplyLine(line);
          line.clear();
        } else if (line.size() < kMaxLineBytes) {
          line += c;
        }
        continue;
      }
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(kPollMs));
    }
    for (std::size_t i = 0; i < files_.size(); ++i) {
      std::error_code error;
      const auto modified = std::filesystem::last_write_time(files_[i].path, error);
      if (error || modified == seen_[i]) continue;
      seen_[i] = modified;
      loop::ParameterChange change{.source = files_[i].path.string(),
                                   .change = files_[i].node + " <- " + files_[i].path.string()};
      try {  // a bad file is refused (all-or-nothing) and logged; the run goes on
        pipeline::LoadParameterFile(*graph_.FindNode(files_[i].node).parameter_state(), files_[i].path);
        change.applied = true;
      } catch (const std::exception& failure) {
        change.error = failure.what();
      }
      Log(std::move(change));
    }
  }
}

}  // namespace tb::cli
