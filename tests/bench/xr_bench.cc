// teleopbench_bench: speed of the XR retargeters and of the retargeting-interface docs' Franka stack pipeline.
//
// Each BM_XrNodeStep/<kind> is one frame of a one-retargeter pipeline fed at its leaves (the controller moving a
// little every frame, squeezed and pulled, so stateful nodes do their full work); BM_FrankaStackPipelineStep is
// scenes/pipelines/franka_stack_xr.yaml (ControllersSource -> ControllerTransform -> Se3AbsRetargeter +
// GripperRetargeter -> TensorReorderer). Upstream runs the same pipeline in Python in 190-234 us per step on these
// machines. Each benchmark reports allocs_per_iter (tests/support/counting_allocator).

#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "retarget/graph/graph.h"
#include "retarget/pipeline/pipeline_file.h"
#include "tests/bench/bench_support.h"
#include "tests/retarget/xr_test_util.h"

namespace tb::retarget {
namespace {

using tb::testing::AllocationCounter;

// What a pipeline's leaves need, written each frame: every ControllerInput leaf gets a controller at `x`, squeezed and
// half pulled; a HandInput leaf a valid hand with a pinch; a pedal leaf a pressed pedal; a TransformMatrix the
// identity.
void FeedLeaves(Graph& graph, double x) {
  for (std::size_t i = 0; i < graph.leaf_inputs().size(); ++i) {
    GroupBuffer& leaf = graph.leaf_input(LeafInputId{i});
    const std::string& group = leaf.type().name();
    if (group == "controller") {
      testing::WriteController(leaf, {.grip_position = {x, 0.1, 0.2}, .grip_rotation = testing::Rz(x),
                                      .aim_position = {x, 0.1, 0.25}, .squeeze = 0.9, .trigger = 0.5,
                                      .thumbstick_x = 0.3, .thumbstick_y = -0.2});
    } else if (group == "hand") {
      testing::WriteHand(leaf, /*all_valid=*/true);
      testing::WriteHandJoint(leaf, HandJoint::kThumbTip, {x, 0, 0}, testing::Rx(0.2));
      testing::WriteHandJoint(leaf, HandJoint::kIndexTip, {x + 0.04, 0, 0}, testing::Rx(0.4));
    } else if (group == "generic_3axis_pedal") {
      leaf.set_float(0, 0.1);
      leaf.set_float(1, 0.6);
      leaf.set_float(2, 0.3);
    } else if (group == "transform") {
      std::span<float> m = leaf.mutable_array<float>(0);
      for (std::size_t e = 0; e < m.size(); ++e) m[e] = (e % 5 == 0) ? 1.0f : 0.0f;
    }
  }
}

void RunXrSteps(benchmark::State& state, Graph graph) {
  ComputeContext context{GraphTime{0, 0}, false, ExecutionState::kRunning};
  FeedLeaves(graph, 0.0);
  graph.Compute(context);  // warm-up
  double x = 0.0;
  AllocationCounter allocations(state);
  for (auto _ : state) {
    x += 1e-4;
    FeedLeaves(graph, x);
    context.graph_time.sim_time_ns += 10'000'000;
    context.graph_time.real_time_ns = context.graph_time.sim_time_ns;
    graph.Compute(context);
    benchmark::DoNotOptimize(graph.output(GraphOutputId{0}).present());
  }
}

// A pipeline of one node `kind` with `config`, its inputs leaves, its output `output` the graph's.
std::string OneNode(const std::string& kind, const std::string& config, const std::string& output) {
  return "nodes:\n  - id: node\n    kind: " + kind + "\n    config: " + config + "\noutputs: {out: [node, " + output +
         "]}\n";
}

struct XrCase {
  const char* label;
  const char* kind;
  const char* config;
  const char* output;
};

const XrCase kCases[] = {
    {"Se3Abs_controller", "Se3AbsRetargeter", "{input_device: controller_right}", "ee_pose"},
    {"Se3Abs_hand_tips", "Se3AbsRetargeter", "{use_wrist_position: false}", "ee_pose"},
    {"Se3Rel_controller", "Se3RelRetargeter", "{input_device: controller_right}", "ee_delta"},
    {"Gripper", "GripperRetargeter", "{}", "gripper_command"},
    {"SO101Clutch", "SO101ClutchRetargeter", "{}", "ee_pose"},
    {"SO101Gripper", "SO101GripperRetargeter", "{}", "gripper_command"},
    {"TriHand", "TriHandMotionControllerRetargeter", "{hand_joint_names: [a, b, c, d, e, f, g]}", "hand_joints"},
    {"TriHandBiManual", "TriHandBiManualMotionControllerRetargeter",
     "{left_hand_joint_names: [a, b, c, d, e, f, g], right_hand_joint_names: [h, i, j, k, l, m, n], "
     "target_joint_names: [a, b, c, d, e, f, g, h, i, j, k, l, m, n]}",
     "hand_joints"},
    {"LocomotionRootCmd", "LocomotionRootCmdRetargeter", "{}", "root_command"},
    {"LocomotionFixedRootCmd", "LocomotionFixedRootCmdRetargeter", "{}", "root_command"},
    {"FootPedalRootCmd", "FootPedalRootCmdRetargeter", "{}", "root_command"},
    {"ControllerTransform", "ControllerTransform", "{}", "controller_right"},
};

void BM_XrNodeStep(benchmark::State& state) {
  const XrCase& c = kCases[state.range(0)];
  state.SetLabel(c.label);
  RunXrSteps(state, pipeline::ParsePipeline(OneNode(c.kind, c.config, c.output), "bench.yaml"));
}
BENCHMARK(BM_XrNodeStep)->DenseRange(0, static_cast<int>(std::size(kCases)) - 1);

void BM_FrankaStackPipelineStep(benchmark::State& state) {
  RunXrSteps(state, pipeline::LoadPipelineFile(std::string(TB_SOURCE_DIR) + "/scenes/pipelines/franka_stack_xr.yaml"));
}
BENCHMARK(BM_FrankaStackPipelineStep);

}  // namespace
}  // namespace tb::retarget
