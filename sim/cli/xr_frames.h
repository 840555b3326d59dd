#pragma once

// `xr:FILE.jsonl`: an XR run replayed from a frames file, the JSON-lines format of `teleopbench retarget`
// (retarget/pipeline/frames_jsonl.h). Every line is read and checked against the run's graph before the run starts
// -- a bad line fails with its file and line, as for `retarget` -- and each line's leaf inputs are kept. At tick
// time t the leaves hold the last line whose t_ns is at or before t (absent before the first line); the line's
// `reset` and `state` are not replayed (the loop owns the run's clock and its reset).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "retarget/graph/group_buffer.h"
#include "sim/loop/xr_stream.h"

namespace tb::cli {

class XrFramesReplay final : public loop::XrStream {
 public:
  /// Keeps the path; the file is read by Bind, against the graph it feeds.
  explicit XrFramesReplay(std::string path);

  std::string description() const override { return "xr:" + path_; }
  /// Reads every line into per-line copies of the graph's leaf inputs. @throws std::exception `FILE:LINE: ...` for a
  /// line that does not fit the graph, or if the file cannot be read or has no line.
  void Bind(retarget::Graph& graph) override;
  void Restart() override {}
  bool Write(std::int64_t t_ns, retarget::Graph& graph) override;

 private:
  std::string path_;
  std::vector<std::int64_t> line_ns_;
  // Per line, one buffer per leaf input of the graph (in Graph::leaf_inputs() order).
  std::vector<std::vector<retarget::GroupBuffer>> lines_;
};

}  // namespace tb::cli
