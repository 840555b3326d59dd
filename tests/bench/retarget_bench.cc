// teleopbench_bench: speed of the retargeting engine.
//
// Every figure that the README quotes as a ratio is measured against a baseline in the same run, because these
// machines are noisy. The baseline for a pipeline step is `BM_BaselineDictStep`: the same SO-101 joint mirror
// written the way upstream's Python engine runs it -- a name-keyed dictionary built from the frame, fresh output
// containers every frame -- but in C++, so the ratio isolates the compiled plan and preallocated buffers.
//
// Each benchmark also reports `allocs_per_iter`, counted by tests/support/counting_allocator.

#include <map>
#include <string>
#include <unordered_map>
#include <vector>

#include <benchmark/benchmark.h>

#include "retarget/graph/graph.h"
#include "retarget/graph/parameter_state.h"
#include "retarget/nodes/so101_pipelines.h"
#include "retarget/pipeline/pipeline_file.h"
#include "tests/bench/bench_support.h"
#include "tests/support/so101_frames.h"

namespace tb::retarget {
namespace {

using tb::testing::AllocationCounter;
using tb::testing::FillSo101Frame;

// One timed frame of a pipeline whose leaf is "leader"/"deviceio_joint_state": move the joints, compute, read the
// action. The frame is filled once before timing; the loop only changes positions, as a device driver does.
void RunPipelineSteps(benchmark::State& state, Graph graph) {
  const LeafInputId device = graph.FindLeafInput("leader", "deviceio_joint_state");
  const GraphOutputId action = graph.FindOutput("action");
  ComputeContext context{GraphTime{0, 0}, false, ExecutionState::kRunning};
  FillSo101Frame(graph.leaf_input(device).mutable_joint_state(0), 0.0);
  graph.Compute(context);  // warm-up
  double phase = 0.0;
  AllocationCounter allocations(state);
  for (auto _ : state) {
    phase += 1e-3;
    JointStateFrame& frame = graph.leaf_input(device).mutable_joint_state(0);
    for (std::size_t i = 0; i < frame.joints.size(); ++i) frame.joints[i].position = phase + 0.1 * double(i);
    context.graph_time.sim_time_ns += 11'111'111;
    graph.Compute(context);
    benchmark::DoNotOptimize(graph.output(action).array<float>(0).back());
  }
}

// One frame of the SO-101 joint pipeline: write the device frame, compute, read the action.
void BM_So101JointPipelineStep(benchmark::State& state) { RunPipelineSteps(state, BuildSo101JointPipeline()); }
BENCHMARK(BM_So101JointPipelineStep);

// The SO-101 ee_pose pipeline (upstream's test_ee_pipeline_action_width shape): forward kinematics of
// gripper_frame_link and the gripper, flattened into an 8-D action.
void BM_So101EePosePipelineStep(benchmark::State& state) {
  RunPipelineSteps(state, BuildSo101EePosePipeline(std::string(TB_SOURCE_DIR) + "/scenes/so101_leader.urdf"));
}
BENCHMARK(BM_So101EePosePipelineStep);

// The baseline: upstream's per-frame algorithm (dict from the frame, per-name lookups, fresh outputs) in C++.
void BM_BaselineDictStep(benchmark::State& state) {
  const std::vector<std::string>& names = So101JointNames();
  JointStateFrame frame;
  FillSo101Frame(frame, 0.0);
  const std::map<std::string, double> scale, offset, sign;  // identity mirror: every lookup misses, as upstream's
  double phase = 0.0;
  AllocationCounter allocations(state);
  for (auto _ : state) {
    phase += 1e-3;
    for (std::size_t i = 0; i < frame.joints.size(); ++i) frame.joints[i].position = phase + 0.1 * double(i);
    // JointStateSource: name -> position dictionary, then the configured names in order.
    std::unordered_map<std::string, double> by_name;
    for (const JointSample& joint : frame.joints) by_name[joint.name] = joint.position;
    std::vector<double> joints;
    for (const std::string& name : names) joints.push_back(by_name.count(name) ? by_name[name] : 0.0);
    // JointStateRetargeter: per-target affine with dictionary defaults, into a fresh group.
    std::map<std::string, double> targets;
    for (std::size_t t = 0; t < names.size(); ++t) {
      auto get = [&](const std::map<std::string, double>& m, double fallback) {
        auto it = m.find(names[t]);
        return it == m.end() ? fallback : it->second;
      };
      targets[names[t]] = get(offset, 0.0) + get(sign, 1.0) * get(scale, 1.0) * joints[t];
    }
    // TensorReorderer: a fresh float32 action filled by label.
    std::vector<float> action(names.size(), 0.0f);
    for (std::size_t k = 0; k < names.size(); ++k) action[k] = static_cast<float>(targets[names[k]]);
    benchmark::DoNotOptimize(action.data());
  }
}
BENCHMARK(BM_BaselineDictStep);

// A parameter change as the tuning UI makes it (Set on the requesting side) and its application at the next
// frame boundary (Sync on the compute side).
void BM_ParameterSetAndSync(benchmark::State& state) {
  Graph graph = BuildSo101JointPipeline();
  ParameterState& parameters = *graph.FindNode("leader_joints").parameter_state();
  double scale = 1.0;
  AllocationCounter allocations(state);
  for (auto _ : state) {
    scale = scale > 1.5 ? 1.0 : scale + 0.001;
    parameters.Set("scale.elbow_flex", ParameterValue{scale});
    parameters.Sync();
  }
}
BENCHMARK(BM_ParameterSetAndSync);

// Sync when nothing changed: the cost every frame pays per tunable node.
void BM_ParameterSyncUnchanged(benchmark::State& state) {
  Graph graph = BuildSo101JointPipeline();
  ParameterState& parameters = *graph.FindNode("leader_joints").parameter_state();
  AllocationCounter allocations(state);
  for (auto _ : state) parameters.Sync();
}
BENCHMARK(BM_ParameterSyncUnchanged);

// Building the SO-101 graph in C++ (nodes, connect-time checks, plan, buffers).
void BM_GraphConstruction(benchmark::State& state) {
  AllocationCounter allocations(state);
  for (auto _ : state) {
    Graph graph = BuildSo101JointPipeline();
    benchmark::DoNotOptimize(&graph);
  }
}
BENCHMARK(BM_GraphConstruction);

// Loading the bundled example pipeline file and building its graph.
void BM_PipelineFileLoad(benchmark::State& state) {
  const std::string path = std::string(TB_SOURCE_DIR) + "/scenes/pipelines/so101_joint_mirror.yaml";
  AllocationCounter allocations(state);
  for (auto _ : state) {
    Graph graph = pipeline::LoadPipelineFile(path);
    benchmark::DoNotOptimize(&graph);
  }
}
BENCHMARK(BM_PipelineFileLoad);

}  // namespace
}  // namespace tb::retarget

BENCHMARK_MAIN();
