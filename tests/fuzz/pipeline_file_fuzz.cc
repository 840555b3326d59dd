// libFuzzer target for the pipeline file loader (retarget/pipeline/pipeline_file.h): any byte string, parsed as a
// pipeline file (YAML or JSON) with the built-in node kinds. ParsePipeline must either build a graph or throw a
// std::exception -- never crash, read out of bounds, loop or allocate without limit -- and a graph it builds must
// be usable: a frames reader and writer attach to it, and an empty reset frame computes (or is rejected by the
// reader for a required leaf input) and writes an output line.
//
// The source name puts the file in scenes/pipelines/, so a relative urdf_path resolves as for the seeds there
// (../so101_leader.urdf); other paths mostly fail to load, which is the expected std::exception.
//
// Found by this fuzzer and fixed: the one-byte file "," (also "- a\n,") made yaml-cpp 0.7's YAML::LoadAll loop for
// ever (jbeder/yaml-cpp#1040); ParsePipeline no longer calls it (see PipelineFileTest.MoreThanOneDocumentIsRefusedAndNeverHangs). The input is
// a seed, so that every run tries it again.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <optional>
#include <string>
#include <string_view>

#include "retarget/graph/graph.h"
#include "retarget/pipeline/frames_jsonl.h"
#include "retarget/pipeline/pipeline_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::optional<tb::retarget::Graph> graph;
  try {
    graph.emplace(tb::pipeline::ParsePipeline(text, TB_SOURCE_DIR "/scenes/pipelines/fuzz.yaml"));
  } catch (const std::exception&) {
    return 0;  // rejected file: the expected outcome for most fuzz inputs
  }

  tb::pipeline::FrameReader reader(*graph, "fuzz.frames.jsonl");
  const tb::pipeline::FrameWriter writer(*graph);
  tb::retarget::ComputeContext context;
  try {
    context = reader.ReadLine(R"({"t_ns": 0, "reset": true})", 1);
  } catch (const std::exception&) {
    return 0;  // a required leaf input (a ValueInput with optional: false) must be given: expected
  }
  graph->Compute(context);  // an exception here escapes: a finding
  std::string out;
  writer.AppendLine(context.graph_time.sim_time_ns, out);
  if (out.empty() || out.back() != '\n') std::abort();
  return 0;
}
