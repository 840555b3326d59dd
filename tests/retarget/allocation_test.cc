// Proves that a frame step performs no heap allocation: this executable links the counting operator new of
// tests/support, and every test counts the allocations of steady-state frames after a warm-up frame.

#include <vector>

#include <gtest/gtest.h>

#include "retarget/graph/graph.h"
#include "retarget/nodes/so101_joint_pipeline.h"
#include "tests/support/counting_allocator.h"

namespace tb::retarget {
namespace {

using tb::testing::CountAllocations;

constexpr int kFrames = 1000;

void FillSo101Frame(JointStateFrame& frame, double phase) {
  const std::vector<std::string>& names = So101JointNames();
  frame.device_id = "so101_leader";
  frame.joints.resize(names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    frame.joints[i].name = names[i];
    frame.joints[i].position = phase + 0.1 * static_cast<double>(i);
  }
}

TEST(AllocationTest, CounterSeesAllocations) {
  // The counter must be able to fail: a deliberate allocation is seen.
  EXPECT_GE(CountAllocations([] {
              std::vector<int> buffer(1000);
              asm volatile("" : : "r"(buffer.data()) : "memory");  // keep the allocation from being elided
            }),
            1);
}

TEST(AllocationTest, So101JointPipelineStepDoesNotAllocate) {
  Graph graph = BuildSo101JointPipeline();
  const LeafInputId device = graph.FindLeafInput("leader", "deviceio_joint_state");
  ComputeContext context{GraphTime{0, 0}, false, ExecutionState::kRunning};
  FillSo101Frame(graph.leaf_input(device).mutable_joint_state(0), 0.0);  // warm-up: the frame's first fill allocates
  graph.Compute(context);

  const long allocations = CountAllocations([&] {
    for (int f = 0; f < kFrames; ++f) {
      FillSo101Frame(graph.leaf_input(device).mutable_joint_state(0), 0.001 * f);
      context.graph_time.sim_time_ns += 11'111'111;
      context.reset = (f % 100 == 0);
      graph.Compute(context);
    }
    for (int f = 0; f < kFrames; ++f) graph.Compute(context);  // absent frames: the hold path
  });
  EXPECT_EQ(allocations, 0);
}

TEST(AllocationTest, ApplyingATunedParameterDoesNotAllocate) {
  Graph graph = BuildSo101JointPipeline();
  const LeafInputId device = graph.FindLeafInput("leader", "deviceio_joint_state");
  ParameterState& parameters = *graph.FindNode("leader_joints").parameter_state();
  FillSo101Frame(graph.leaf_input(device).mutable_joint_state(0), 0.0);
  graph.Compute({});

  for (int f = 0; f < 10; ++f) {
    parameters.Set("scale.elbow_flex", ParameterValue{1.0 + 0.1 * f});  // the tuning side may allocate
    FillSo101Frame(graph.leaf_input(device).mutable_joint_state(0), 0.0);
    EXPECT_EQ(CountAllocations([&] { graph.Compute({}); }), 0) << "frame " << f;
  }
}

}  // namespace
}  // namespace tb::retarget
