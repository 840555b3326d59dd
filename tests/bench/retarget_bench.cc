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
#include "retarget/nodes/joint_state_retargeter.h"
#include "retarget/nodes/joint_state_source.h"
#include "retarget/nodes/so101_joint_pipeline.h"
#include "retarget/nodes/tensor_reorderer.h"
#include "retarget/pipeline/pipeline_file.h"
#include "tests/support/counting_allocator.h"

namespace tb::retarget {
namespace {

// Reports allocations per iteration of the timed loop.
class AllocationCounter {
 public:
  explicit AllocationCounter(benchmark::State& state) : state_(state), start_(tb::testing::AllocationCount()) {}
  ~AllocationCounter() {
    state_.counters["allocs_per_iter"] = benchmark::Counter(
        static_cast<double>(tb::testing::AllocationCount() - start_), benchmark::Counter::kAvgIterations);
  }

 private:
  benchmark::State& state_;
  long start_;
};

// The leader frame a device would deliver: six named joints, positions moving every frame.
void FillFrame(JointStateFrame& frame, double phase) {
  const std::vector<std::string>& names = So101JointNames();
  frame.device_id = "so101_leader";
  frame.joints.resize(names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    frame.joints[i].name = names[i];
    frame.joints[i].position = phase + 0.1 * static_cast<double>(i);
  }
}

// One frame of the SO-101 joint pipeline: write the device frame, compute, read the action.
void BM_So101JointPipelineStep(benchmark::State& state) {
  Graph graph = BuildSo101JointPipeline();
  const LeafInputId device = graph.FindLeafInput("leader", "deviceio_joint_state");
  const GraphOutputId action = graph.FindOutput("action");
  ComputeContext context{GraphTime{0, 0}, false, ExecutionState::kRunning};
  FillFrame(graph.leaf_input(device).mutable_joint_state(0), 0.0);
  graph.Compute(context);  // warm-up
  double phase = 0.0;
  AllocationCounter allocations(state);
  for (auto _ : state) {
    phase += 1e-3;
    JointStateFrame& frame = graph.leaf_input(device).mutable_joint_state(0);
    for (std::size_t i = 0; i < frame.joints.size(); ++i) frame.joints[i].position = phase + 0.1 * double(i);
    context.graph_time.sim_time_ns += 11'111'111;
    graph.Compute(context);
    benchmark::DoNotOptimize(graph.output(action).array<float>(0)[5]);
  }
}
BENCHMARK(BM_So101JointPipelineStep);

// The SO-101 ee_pose pipeline (upstream's test_ee_pipeline_action_width shape): JointStateSource -> JointStateRetargeter
// (ee_pose: URDF FK of gripper_frame_link, gripper normalisation) -> TensorReorderer (8-D action).
Graph BuildSo101EePosePipeline() {
  const std::vector<std::string>& joints = So101JointNames();
  const std::vector<std::string> ee = {"pos_x", "pos_y", "pos_z", "quat_x", "quat_y", "quat_z", "quat_w"};
  std::vector<std::string> order = ee;
  order.push_back("gripper_value");
  GraphBuilder builder;
  NodeHandle source = builder.Add<JointStateSource>("leader", JointStateSourceConfig{"so101_leader", joints});
  JointStateRetargeterConfig config{.device_joints = joints};
  config.urdf_path = std::string(TB_SOURCE_DIR) + "/scenes/so101_leader.urdf";
  config.ee_link = "gripper_frame_link";
  config.gripper_open = 1.0;
  config.gripper_close = 0.0;
  NodeHandle retargeter = builder.Add<JointStateRetargeter>("leader_ee", JointStateRetargeterMode::kEePose, config);
  retargeter.Connect({{"joints", source.Output("joints")}});
  NodeHandle reorderer = builder.Add<TensorReorderer>(
      "action_reorderer",
      TensorReordererConfig{.inputs = {{"ee_pose", ee, TensorReordererInputType::kArray},
                                       {"gripper_command", {"gripper_value"}, TensorReordererInputType::kScalar}},
                            .output_order = order});
  reorderer.Connect({{"ee_pose", retargeter.Output("ee_pose")}, {"gripper_command", retargeter.Output("gripper_command")}});
  return std::move(builder).Build(OutputCombiner({{"action", reorderer.Output("output")}}));
}

void BM_So101EePosePipelineStep(benchmark::State& state) {
  Graph graph = BuildSo101EePosePipeline();
  const LeafInputId device = graph.FindLeafInput("leader", "deviceio_joint_state");
  const GraphOutputId action = graph.FindOutput("action");
  ComputeContext context{GraphTime{0, 0}, false, ExecutionState::kRunning};
  FillFrame(graph.leaf_input(device).mutable_joint_state(0), 0.0);
  graph.Compute(context);
  double phase = 0.0;
  AllocationCounter allocations(state);
  for (auto _ : state) {
    phase += 1e-3;
    JointStateFrame& frame = graph.leaf_input(device).mutable_joint_state(0);
    for (std::size_t i = 0; i < frame.joints.size(); ++i) frame.joints[i].position = phase + 0.1 * double(i);
    context.graph_time.sim_time_ns += 11'111'111;
    graph.Compute(context);
    benchmark::DoNotOptimize(graph.output(action).array<float>(0)[7]);
  }
}
BENCHMARK(BM_So101EePosePipelineStep);

// The baseline: upstream's per-frame algorithm (dict from the frame, per-name lookups, fresh outputs) in C++.
void BM_BaselineDictStep(benchmark::State& state) {
  const std::vector<std::string>& names = So101JointNames();
  JointStateFrame frame;
  FillFrame(frame, 0.0);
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
