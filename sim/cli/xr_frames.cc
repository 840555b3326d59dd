#include "sim/cli/xr_frames.h"

#include <algorithm>
#include <string_view>

#include "retarget/core/error.h"
#include "retarget/core/read_file.h"
#include "retarget/pipeline/frames_jsonl.h"

namespace tb::cli {

XrFramesReplay::XrFramesReplay(std::string path) : path_(std::move(path)) {}

void XrFramesReplay::Bind(retarget::Graph& graph) {
  const std::string text = ReadRegularFile(path_, kMaxTraceFileBytes, "--stream xr:", "frames file");
  pipeline::FrameReader reader(graph, path_);
  line_ns_.clear();
  lines_.clear();
  std::size_t line_number = 0;
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    const std::string_view line(text.data() + begin, end - begin);
    ++line_number;
    begin = end + 1;
    if (line.empty() && begin >= text.size()) break;  // the final line break
    const retarget::ComputeContext context = reader.ReadLine(line, line_number);  // throws FILE:LINE: ...
    std::vector<retarget::GroupBuffer> leaves;
    leaves.reserve(graph.leaf_inputs().size());
    for (std::size_t i = 0; i < graph.leaf_inputs().size(); ++i) {
      const retarget::GroupBuffer& leaf = graph.leaf_input(retarget::LeafInputId{i});
      leaves.emplace_back(leaf.type());
      leaves.back().CopyFrom(leaf);
    }
    line_ns_.push_back(context.graph_time.sim_time_ns);
    lines_.push_back(std::move(leaves));
  }
  TB_THROW_UNLESS(!lines_.empty(), path_, ": the frames file has no line");
  // Reading left the last line in the leaves: the run starts from nothing.
  for (std::size_t i = 0; i < graph.leaf_inputs().size(); ++i) graph.leaf_input(retarget::LeafInputId{i}).set_absent();
}

bool XrFramesReplay::Write(std::int64_t t_ns, retarget::Graph& graph) {
  const auto after = std::upper_bound(line_ns_.begin(), line_ns_.end(), t_ns);
  if (after == line_ns_.begin()) return false;  // before the first line
  const std::vector<retarget::GroupBuffer>& line = lines_[static_cast<std::size_t>(after - line_ns_.begin()) - 1];
  bool wrote = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    graph.leaf_input(retarget::LeafInputId{i}).CopyFrom(line[i]);
    wrote = wrote || line[i].present();
  }
  return wrote;
}

}  // namespace tb::cli
