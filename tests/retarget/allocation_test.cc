// Proves that a frame step performs no heap allocation: this executable links the allocation counter of
// tests/support (operator new and malloc), and every test counts the allocations of frames after a warm-up frame.

#include <vector>

#include <gtest/gtest.h>

#include "retarget/graph/graph.h"
#include "retarget/graph/parameter_state.h"
#include "retarget/nodes/joint_state_retargeter.h"
#include "retarget/nodes/joint_state_source.h"
#include "retarget/nodes/joint_lead_compensator.h"
#include "retarget/nodes/rate_limiters.h"
#include "retarget/nodes/so101_pipelines.h"
#include "tests/support/counting_allocator.h"
#include "tests/support/so101_frames.h"

namespace tb::retarget {
namespace {

using tb::testing::CountAllocations;
using tb::testing::FillSo101Frame;

constexpr int kFrames = 1000;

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

// The joint mirror with a JointLeadCompensator behind it (its velocity filter, held inputs, resets).
TEST(AllocationTest, JointLeadCompensatorDoesNotAllocate) {
  const std::vector<std::string>& joints = So101JointNames();
  GraphBuilder builder;
  NodeHandle source = builder.Add<JointStateSource>("leader", JointStateSourceConfig{"so101_leader", joints});
  NodeHandle mirror = builder.Add<JointStateRetargeter>("leader_joints", JointStateRetargeterMode::kJoint,
                                                        JointStateRetargeterConfig{.device_joints = joints});
  mirror.Connect({{"joints", source.Output("joints")}});
  NodeHandle lead = builder.Add<JointLeadCompensator>("lead", joints, JointLeadCompensatorConfig{.lead_s = 0.05});
  lead.Connect({{"joint_targets", mirror.Output("joint_targets")}});
  Graph graph = std::move(builder).Build(OutputCombiner({{"joints", lead.Output("joint_targets")}}));
  const LeafInputId device = graph.FindLeafInput("leader", "deviceio_joint_state");
  ComputeContext context{GraphTime{0, 0}, false, ExecutionState::kRunning};
  FillSo101Frame(graph.leaf_input(device).mutable_joint_state(0), 0.0);
  graph.Compute(context);
  const long allocations = CountAllocations([&] {
    for (int f = 0; f < kFrames; ++f) {
      if (f % 3 == 0) FillSo101Frame(graph.leaf_input(device).mutable_joint_state(0), 0.001 * f);  // 1 in 3 new
      context.graph_time.sim_time_ns += 10'000'000;
      context.reset = (f % 250 == 0);
      graph.Compute(context);
    }
  });
  EXPECT_EQ(allocations, 0);
}

// ee_pose mode (URDF forward kinematics, clutch) behind both rate limiters, through engage, pause, re-engage,
// dropped frames and resets.
TEST(AllocationTest, EePosePipelineWithRateLimitersDoesNotAllocate) {
  const std::vector<std::string>& joints = So101JointNames();
  GraphBuilder builder;
  NodeHandle source = builder.Add<JointStateSource>("leader", JointStateSourceConfig{"so101_leader", joints});
  JointStateRetargeterConfig config{.device_joints = joints};
  config.urdf_path = std::string(TB_SOURCE_DIR) + "/scenes/so101_leader.urdf";
  config.ee_link = "gripper_frame_link";
  config.gripper_open = 1.0;
  config.gripper_close = 0.0;
  config.clutch = true;
  NodeHandle ee = builder.Add<JointStateRetargeter>("leader_ee", JointStateRetargeterMode::kEePose, config);
  ee.Connect({{"joints", source.Output("joints")}});
  RateLimiterConfig limits;
  limits.reject_linear_velocity = 2.0;
  limits.reject_joint_velocity = 15.0;
  NodeHandle harness = builder.Add<EePoseRateLimiter>("harness", limits);
  harness.Connect({{"ee_pose", ee.Output("ee_pose")}});
  NodeHandle joint_harness = builder.Add<JointRateLimiter>("joint_harness", joints, limits);
  joint_harness.Connect({{"joint_targets", source.Output("joints")}});

  Graph graph = std::move(builder).Build(OutputCombiner({{"ee_pose", harness.Output("ee_pose")},
                                                         {"gripper", ee.Output("gripper_command")},
                                                         {"joints", joint_harness.Output("joint_targets")}}));
  const LeafInputId device = graph.FindLeafInput("leader", "deviceio_joint_state");
  ComputeContext context{GraphTime{0, 0}, false, ExecutionState::kRunning};
  FillSo101Frame(graph.leaf_input(device).mutable_joint_state(0), 0.0);
  graph.Compute(context);

  const long allocations = CountAllocations([&] {
    for (int f = 0; f < kFrames; ++f) {
      if (f % 7 != 3) FillSo101Frame(graph.leaf_input(device).mutable_joint_state(0), 0.001 * f);  // some drop
      context.graph_time.sim_time_ns += 16'666'667;
      context.graph_time.real_time_ns = context.graph_time.sim_time_ns;
      context.execution_state = (f / 100) % 2 == 0 ? ExecutionState::kRunning : ExecutionState::kPaused;
      context.reset = (f % 250 == 0);
      graph.Compute(context);
    }
  });
  EXPECT_EQ(allocations, 0);
}

}  // namespace
}  // namespace tb::retarget
