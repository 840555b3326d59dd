#include "sim/cli/retarget_command.h"

#include <unistd.h>

#include <CLI/CLI.hpp>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <string_view>
#include <utility>

#include "retarget/core/atomic_file.h"
#include "retarget/core/error.h"
#include "retarget/graph/graph.h"
#include "retarget/pipeline/frames_jsonl.h"
#include "retarget/pipeline/pipeline_file.h"
#include "sim/cli/usage.h"

namespace tb::cli {
namespace {

constexpr std::string_view kStdinName = "<stdin>";

// Reads lines from a file or stdin, one reused buffer for every line. A line is returned as soon as its '\n'
// arrives, which the interactive mode needs, and reading stops one byte past pipeline::kMaxFrameLineBytes, so a
// hostile input without newlines costs bounded memory (POSIX getline would grow its buffer to the whole input).
class LineSource {
 public:
  explicit LineSource(const std::string& path) : name_(path == "-" ? std::string(kStdinName) : path) {
    if (path == "-") {
      file_ = stdin;
    } else {
      file_ = std::fopen(path.c_str(), "rb");
      if (file_ == nullptr) TB_THROW("retarget: cannot open frames '", path, "': ", std::strerror(errno));
      owned_ = true;
    }
  }
  ~LineSource() {
    if (owned_) std::fclose(file_);
  }
  LineSource(const LineSource&) = delete;
  LineSource& operator=(const LineSource&) = delete;

  /// The next line without its '\n'; false at the end of the input.
  bool Next(std::string_view& line) {
    buffer_.clear();
    int c = 0;
    while ((c = getc_unlocked(file_)) != EOF && c != '\n') {
      if (buffer_.size() == pipeline::kMaxFrameLineBytes) {
        TB_THROW(name_, ":", line_number_ + 1, ": the line is longer than ", pipeline::kMaxFrameLineBytes,
                 " bytes, the most a frame line holds");
      }
      buffer_.push_back(static_cast<char>(c));
    }
    if (std::ferror(file_)) TB_THROW("retarget: cannot read frames '", name_, "': ", std::strerror(errno));
    if (c == EOF && buffer_.empty()) return false;
    ++line_number_;
    line = buffer_;
    return true;
  }

  const std::string& name() const { return name_; }
  /// The number of the line Next() returned last, from 1.
  std::size_t line_number() const { return line_number_; }

 private:
  std::string name_;
  std::FILE* file_ = nullptr;
  bool owned_ = false;
  std::string buffer_;  // one line; its capacity is reused
  std::size_t line_number_ = 0;
};

// Writes to stdout, or to a temporary file beside the output (tb::PendingFile) that Commit() renames into place.
// Without a Commit (an exception unwinding) the temporary file is removed, so no half-written output is left behind.
class OutputSink {
 public:
  explicit OutputSink(const std::string& path) {
    if (path.empty()) {
      file_ = stdout;
      name_ = "<stdout>";
      return;
    }
    pending_.emplace(path, "retarget: --out");
    file_ = std::fopen(pending_->temporary().c_str(), "wb");
    if (file_ == nullptr) {
      TB_THROW("retarget: cannot open '", pending_->temporary().string(), "' for --out '", path,
               "': ", std::strerror(errno));
    }
    name_ = path;
  }
  ~OutputSink() {
    if (pending_.has_value() && file_ != nullptr) std::fclose(file_);  // not committed: pending_ removes the file
  }
  OutputSink(const OutputSink&) = delete;
  OutputSink& operator=(const OutputSink&) = delete;

  void Write(std::string_view text) {
    if (std::fwrite(text.data(), 1, text.size(), file_) != text.size()) ThrowWriteError();
  }
  void Flush() {
    if (std::fflush(file_) != 0) ThrowWriteError();
  }

  void Commit() {
    Flush();
    if (!pending_.has_value()) return;
    if (std::fclose(std::exchange(file_, nullptr)) != 0) ThrowWriteError();
    pending_->Commit();
  }

 private:
  [[noreturn]] void ThrowWriteError() const {
    TB_THROW("retarget: cannot write '", name_, "': ", std::strerror(errno));
  }

  std::string name_;
  std::optional<PendingFile> pending_;  // empty for stdout
  std::FILE* file_ = nullptr;
};

}  // namespace

void AddRetargetCommand(CLI::App& app) {
  auto options = std::make_shared<RetargetOptions>();
  CLI::App* command = app.add_subcommand(
      "retarget", "Run a pipeline file on JSON-lines frames and write one JSON line of graph outputs per frame");
  command->add_option("--pipeline", options->pipeline, "Pipeline file (YAML or JSON)")->required();
  command
      ->add_option("--frames", options->frames,
                   "Frames, one JSON object per line; '-' reads stdin and flushes each output line at once")
      ->required();
  command->add_option("--out", options->out,
                      "Output file (default: stdout); written to a temporary file and renamed on success");
  command->footer(
      "Input line:  {\"t_ns\": 0, \"reset\": false, \"state\": \"running\", "
      "\"inputs\": {\"<leaf id>\": {\"<input>\": VALUE or null}}}\n"
      "Output line: {\"t_ns\": 0, \"outputs\": {\"action\": {\"action_flat\": [...]}}}\n"
      "The formats are specified in retarget/pipeline/pipeline_file.h and retarget/pipeline/frames_jsonl.h.\n");
  command->callback([options] { RunRetarget(*options); });
}

void RunRetarget(const RetargetOptions& options) {
  CheckOutputIsNotAnInput("retarget", {"--out", options.out},
                          {{"--frames", options.frames}, {"--pipeline", options.pipeline}});
  retarget::Graph graph = pipeline::LoadPipelineFile(options.pipeline);
  LineSource input(options.frames);
  OutputSink output(options.out);
  const bool interactive = options.frames == "-";

  pipeline::FrameReader reader(graph, input.name());
  pipeline::FrameWriter writer(graph);
  std::string text;  // one output line, its capacity reused
  std::string_view line;
  std::size_t frames = 0;
  std::chrono::steady_clock::duration compute_time{0};
  while (input.Next(line)) {
    const retarget::ComputeContext context = reader.ReadLine(line, input.line_number());
    const auto start = std::chrono::steady_clock::now();
    graph.Compute(context);
    compute_time += std::chrono::steady_clock::now() - start;
    ++frames;

    text.clear();
    writer.AppendLine(context.graph_time.sim_time_ns, text);
    output.Write(text);
    if (interactive) output.Flush();  // a driving process waits for this answer before it sends the next frame
  }
  output.Commit();

  if (frames == 0) {
    std::fprintf(stderr, "teleopbench retarget: no frames\n");
    return;
  }
  const double mean_us = std::chrono::duration<double, std::micro>(compute_time).count() / static_cast<double>(frames);
  std::fprintf(stderr, "teleopbench retarget: %zu frame%s, mean Graph::Compute time %.3f us per frame\n", frames,
               frames == 1 ? "" : "s", mean_us);
}

}  // namespace tb::cli
