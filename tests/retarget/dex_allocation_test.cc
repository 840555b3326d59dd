// The dexterous-hand retargeters allocate nothing per frame in teleopbench's code. NLopt's own allocations are not
// seen here: libnlopt is a shared library, so neither the malloc wrap nor our operator new reaches its mallocs (its
// SLSQP work arrays, a few per solve; the README gives the count measured under valgrind).

#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "retarget/graph/graph.h"
#include "retarget/graph/parameter_state.h"
#include "retarget/graph/standard_groups.h"
#include "retarget/nodes/dex_hand_retargeter.h"
#include "tests/support/counting_allocator.h"

namespace tb::retarget {
namespace {

using tb::testing::CountAllocations;

constexpr int kFrames = 200;

std::string LeapFile(const std::string& name) { return std::string(TB_SOURCE_DIR) + "/scenes/hands/leap_hand/" + name; }

DexHandRetargeterConfig Config(const std::string& side, const std::string& yml) {
  return {.hand_retargeting_config = LeapFile("leap_hand_" + side + yml),
          .handtracking_to_baselink_frame_transform = {0, -1, 0, -1, 0, 0, 0, 0, -1},
          .hand_side = side};
}

// A hand opening and closing a little with `phase`: wrist at the origin, identity, the tips ahead of it.
void WriteHand(GroupBuffer& hand, double phase) {
  std::span<float> positions = hand.mutable_array<float>(kHandJointPositions);
  std::span<float> orientations = hand.mutable_array<float>(kHandJointOrientations);
  std::span<std::uint8_t> valid = hand.mutable_array<std::uint8_t>(kHandJointValid);
  for (std::size_t j = 0; j < kNumHandJoints; ++j) {
    const double along = 0.01 * static_cast<double>(j % 5);
    positions[3 * j] = static_cast<float>(0.01 * static_cast<double>(j / 5) - 0.02);
    positions[3 * j + 1] = static_cast<float>(0.01 * phase);
    positions[3 * j + 2] = static_cast<float>(-0.05 - along * (1.0 + 0.3 * phase));  // fingers along -z
    orientations[4 * j] = 0.0f;
    orientations[4 * j + 1] = 0.0f;
    orientations[4 * j + 2] = 0.0f;
    orientations[4 * j + 3] = 1.0f;
    valid[j] = 1;
  }
  positions[3] = positions[4] = positions[5] = 0.0f;  // the wrist
}

TEST(DexAllocationTest, DexHandRetargeterStepDoesNotAllocate) {
  for (const char* yml : {".yml", "_dexpilot.yml", "_position.yml"}) {
    GraphBuilder builder;
    NodeHandle node = builder.Add<DexHandRetargeter>("hand", Config("right", yml));
    Graph graph = std::move(builder).Build(OutputCombiner({{"joints", node.Output("hand_joints")}}));
    const LeafInputId leaf = graph.FindLeafInput("hand", "hand_right");
    ParameterState& parameters = *graph.FindNode("hand").parameter_state();
    ComputeContext context{GraphTime{0, 0}, false, ExecutionState::kRunning};
    WriteHand(graph.leaf_input(leaf), 0.0);
    graph.Compute(context);  // warm-up

    const long allocations = CountAllocations([&] {
      for (int f = 0; f < kFrames; ++f) {
        WriteHand(graph.leaf_input(leaf), std::sin(0.05 * f));
        context.reset = (f % 50 == 49);
        graph.Compute(context);
      }
      for (int f = 0; f < 10; ++f) graph.Compute(context);  // absent frames
    });
    EXPECT_EQ(allocations, 0) << yml;
    WriteHand(graph.leaf_input(leaf), 0.2);
    graph.Compute(context);
    EXPECT_NE(graph.output("joints").float_at(0), 0.0) << yml;  // the solver ran (an absent hand gives 0)
    parameters.Set("low_pass_alpha", 0.5);  // the tuning side may allocate; applying it may not
    WriteHand(graph.leaf_input(leaf), 0.5);
    EXPECT_EQ(CountAllocations([&] { graph.Compute(context); }), 0) << yml;
  }
}

TEST(DexAllocationTest, DexBiManualStepDoesNotAllocate) {
  GraphBuilder builder;
  std::vector<std::string> targets;
  for (int j = 0; j < 16; ++j) targets.push_back(std::to_string(j));
  NodeHandle node = builder.Add<DexBiManualRetargeter>("hands", Config("left", ".yml"), Config("right", ".yml"), targets);
  Graph graph = std::move(builder).Build(OutputCombiner({{"joints", node.Output("hand_joints")}}));
  const LeafInputId left = graph.FindLeafInput("hands", "hand_left");
  const LeafInputId right = graph.FindLeafInput("hands", "hand_right");
  ComputeContext context{GraphTime{0, 0}, false, ExecutionState::kRunning};
  WriteHand(graph.leaf_input(left), 0.0);
  WriteHand(graph.leaf_input(right), 0.0);
  graph.Compute(context);
  EXPECT_EQ(CountAllocations([&] {
              for (int f = 0; f < kFrames; ++f) {
                WriteHand(graph.leaf_input(left), std::sin(0.05 * f));
                WriteHand(graph.leaf_input(right), std::cos(0.05 * f));
                graph.Compute(context);
              }
            }),
            0);
}

}  // namespace
}  // namespace tb::retarget
