#pragma once

// `teleopbench retarget`: runs a pipeline file on JSON-lines frames and writes one JSON line of graph outputs per
// frame (the formats are in retarget/pipeline/pipeline_file.h and retarget/pipeline/frames_jsonl.h).

#include <string>

namespace CLI {
class App;
}  // namespace CLI

namespace tb::cli {

struct RetargetOptions {
  std::string pipeline;  ///< pipeline file, YAML or JSON
  std::string frames;    ///< frames file, or "-" for stdin (then every output line is flushed at once)
  std::string out;       ///< output file; empty for stdout
};

/// Adds the `retarget` subcommand to `app`; its callback calls RunRetarget, which throws on error.
void AddRetargetCommand(CLI::App& app);

/// Loads the pipeline, then reads, computes and writes frame by frame. With an output file, writes a temporary file
/// next to it and renames it into place only on success, so a failed run leaves no partial output. At the end
/// prints a one-line summary (frames, mean Graph::Compute time) to stderr.
/// @throws std::exception on any pipeline, frame or I/O error; the message names the file and line.
void RunRetarget(const RetargetOptions& options);

}  // namespace tb::cli
