// JointLeadCompensator (retarget/nodes/joint_lead_compensator.h): the prediction along a filtered velocity, held
// inputs, a still arm, resets, live parameters and its configuration errors.

#include "retarget/nodes/joint_lead_compensator.h"

#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"
#include "retarget/graph/graph.h"
#include "retarget/graph/parameter_state.h"

namespace tb::retarget {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

constexpr double kTol = 1e-12;
constexpr std::int64_t kTickNs = 10'000'000;  // 10 ms

// A graph of one JointLeadCompensator over two joints, fed from outside.
class LeadGraph {
 public:
  explicit LeadGraph(JointLeadCompensatorConfig config) {
    GraphBuilder builder;
    NodeHandle handle = builder.Add<JointLeadCompensator>("lead", std::vector<std::string>{"a", "b"}, config);
    node_ = &handle.mutable_node();
    graph_ = std::make_unique<Graph>(
        std::move(builder).Build(OutputCombiner({{"targets", handle.Output("joint_targets")}})));
    input_ = graph_->FindLeafInput("lead", "joint_targets");
  }
  std::vector<double> Run(double a, double b, std::int64_t t_ns, bool reset = false) {
    GroupBuffer& in = graph_->leaf_input(input_);
    in.set_float(0, a);
    in.set_float(1, b);
    graph_->Compute({GraphTime{t_ns, t_ns}, reset, ExecutionState::kRunning});
    const GroupBuffer& out = graph_->output("targets");
    return {out.float_at(0), out.float_at(1)};
  }
  ParameterState& parameters() { return *node_->parameter_state(); }

 private:
  std::unique_ptr<Graph> graph_;
  LeafInputId input_;
  Node* node_;
};

TEST(JointLeadCompensatorTest, ARampIsPredictedLeadAheadOnceTheFilterHasSettled) {
  LeadGraph graph({.lead_s = 0.05, .velocity_cutoff_hz = 20.0});
  const double velocity = 2.0;  // rad/s on joint a; b still
  std::vector<double> out;
  for (int k = 0; k < 200; ++k) out = graph.Run(velocity * k * 1e-2, 0.3, k * kTickNs);
  const double q = velocity * 199 * 1e-2;
  EXPECT_NEAR(out[0], q + 0.05 * velocity, 1e-9);  // a first-order filter converges to the constant velocity
  EXPECT_NEAR(out[1], 0.3, kTol);
}

TEST(JointLeadCompensatorTest, TheFirstFramePassesThroughAndLeadZeroIsTheInput) {
  LeadGraph graph({.lead_s = 0.1});
  EXPECT_EQ(graph.Run(1.0, -1.0, 0), (std::vector<double>{1.0, -1.0}));
  graph.parameters().Set("lead_s", ParameterValue{0.0});
  for (int k = 1; k < 20; ++k) {
    const std::vector<double> out = graph.Run(1.0 + 0.1 * k, -1.0, k * kTickNs);
    EXPECT_EQ(out[0], 1.0 + 0.1 * k) << "tick " << k;
  }
}

// A 30 Hz leader in a 100 Hz loop: the input holds for 3 or 4 ticks between samples. The velocity is measured
// over the time between changes, so it is the true velocity, not a spike on one tick and zero on the others.
TEST(JointLeadCompensatorTest, AHeldInputGivesTheVelocityBetweenChangesNotSpikes) {
  LeadGraph graph({.lead_s = 0.1, .velocity_cutoff_hz = 1000.0});  // beta ~ 1: the raw estimate
  const double velocity = 1.5;
  std::vector<double> out;
  double held = 0.0;
  for (int k = 0; k <= 40; ++k) {
    const std::int64_t t_ns = k * kTickNs;
    if (k % 3 == 0) held = velocity * static_cast<double>(t_ns) * 1e-9;  // a new sample every 30 ms
    out = graph.Run(held, 0.0, t_ns);
    if (k >= 3) {
      EXPECT_NEAR(out[0], held + 0.1 * velocity, 1e-9) << "tick " << k;
    }
  }
}

TEST(JointLeadCompensatorTest, AStillArmIsNotExtrapolatedAndAResetStartsAgain) {
  LeadGraph graph({.lead_s = 0.1, .velocity_cutoff_hz = 1000.0, .max_hold_s = 0.05});
  for (int k = 0; k < 10; ++k) graph.Run(0.1 * k, 0.0, k * kTickNs);  // 10 rad/s
  EXPECT_GT(graph.Run(0.9, 0.0, 10 * kTickNs)[0], 0.9);  // unchanged for 10 ms: still extrapolated
  EXPECT_EQ(graph.Run(0.9, 0.0, 16 * kTickNs)[0], 0.9);  // unchanged for 70 ms > max_hold_s: still
  graph.Run(0.0, 0.0, 17 * kTickNs);
  EXPECT_EQ(graph.Run(5.0, 0.0, 18 * kTickNs, /*reset=*/true)[0], 5.0) << "a reset must forget the velocity";
}

TEST(JointLeadCompensatorTest, ParametersAreLiveAndBounded) {
  LeadGraph graph({});
  EXPECT_EQ(std::get<double>(graph.parameters().Get("lead_s")), 0.0);
  EXPECT_EQ(std::get<double>(graph.parameters().Get("velocity_cutoff_hz")), 5.0);
  EXPECT_THROW(graph.parameters().Set("lead_s", ParameterValue{2.0}), tb::Error);
  EXPECT_THROW(graph.parameters().Set("velocity_cutoff_hz", ParameterValue{0.0}), tb::Error);
}

TEST(JointLeadCompensatorTest, BadConfigurationsNameTheNode) {
  EXPECT_THAT([] { JointLeadCompensator("lead", {}); }, ThrowsMessage<tb::Error>(HasSubstr("node 'lead': joint_names is empty")));
  EXPECT_THAT([] { JointLeadCompensator("lead", {"a", "a"}); },
              ThrowsMessage<tb::Error>(HasSubstr("joint 'a' is listed twice")));
  EXPECT_THAT([] { JointLeadCompensator("lead", {"a"}, {.lead_s = -0.1}); },
              ThrowsMessage<tb::Error>(HasSubstr("lead_s must be in [0, 1] s, got -0.1")));
  EXPECT_THAT([] { JointLeadCompensator("lead", {"a"}, {.velocity_cutoff_hz = 0}); },
              ThrowsMessage<tb::Error>(HasSubstr("velocity_cutoff_hz must be in (0, 1000]")));
  EXPECT_THAT([] { JointLeadCompensator("lead", {"a"}, {.max_hold_s = 0}); },
              ThrowsMessage<tb::Error>(HasSubstr("max_hold_s must be > 0")));
}

}  // namespace
}  // namespace tb::retarget
