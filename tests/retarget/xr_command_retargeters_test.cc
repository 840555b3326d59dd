// The XR command retargeters: GripperRetargeter (retarget/nodes/gripper_retargeter.h), the TriHand retargeters
// (trihand_retargeter.h), the locomotion and foot-pedal root commands (locomotion_retargeters.h) and
// SO101GripperRetargeter (so101_gripper_retargeter.h). The expected values are upstream's, printed by its code, and
// the cases of its test_so101_retargeters.py and test_retargeter_reset.py
// (NVIDIA/IsaacTeleop@eb2cbd57:src/core/retargeting_engine_tests/python/); teleopbench's own additions are
// construction errors, NaN inputs and the reset pulse on every stateful node. Every node runs inside a real Graph.

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"
#include "retarget/graph/graph.h"
#include "retarget/graph/standard_groups.h"
#include "retarget/nodes/gripper_retargeter.h"
#include "retarget/nodes/locomotion_retargeters.h"
#include "retarget/nodes/so101_gripper_retargeter.h"
#include "retarget/nodes/trihand_retargeter.h"

namespace tb::retarget {
namespace {

using ::testing::ElementsAre;
using ::testing::ElementsAreArray;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

// Values such as ±1, 0 and the clamp bounds come out exactly.
constexpr double kExact = 0.0;
// Double arithmetic on short decimals (a few roundings of 1e-16 each).
constexpr double kDoubleTol = 1e-12;
// float32 outputs of magnitude <= 1: one rounding is at most 6e-8.
constexpr double kFloat32Tol = 1e-7;
// Upstream's printed values have 7 decimals, so they are within 5e-8 of the true value; with a float32 rounding on
// top, 1e-7 still holds.
constexpr double kPrintedTol = 1e-7;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---- a one-node graph ----

// One node inside a real Graph, every output of it a graph output and every input a leaf input.
class OneNodeGraph {
 public:
  explicit OneNodeGraph(std::unique_ptr<Node> node) {
    GraphBuilder builder;
    NodeHandle handle = builder.Add(std::move(node));
    node_ = &handle.mutable_node();
    std::vector<std::pair<std::string, OutputSelector>> outputs;
    for (const std::string& name : node_->OutputNames()) outputs.emplace_back(name, handle.Output(name));
    graph_ = std::make_unique<Graph>(std::move(builder).Build(OutputCombiner(std::move(outputs))));
  }

  /// The leaf input `name`, absent until written; absent again after every Run.
  GroupBuffer& Input(std::string_view name) { return graph_->leaf_input(graph_->FindLeafInput(node_->name(), name)); }
  void Run(bool reset = false, ExecutionState state = ExecutionState::kRunning) {
    frame_ns_ += 16'666'667;
    graph_->Compute({GraphTime{frame_ns_, frame_ns_}, reset, state});
  }
  const GroupBuffer& Output(std::string_view name) const { return graph_->output(name); }
  const Graph& graph() const { return *graph_; }
  template <typename NodeT>
  const NodeT& node() const {
    return static_cast<const NodeT&>(*node_);
  }

 private:
  std::unique_ptr<Graph> graph_;
  Node* node_ = nullptr;
  std::int64_t frame_ns_ = 0;
};

struct Controller {
  double trigger = 0.0;
  double squeeze = 0.0;
  double stick_x = 0.0;
  double stick_y = 0.0;
};

// Writes a present controller: a valid identity grip and aim pose at the origin and the given analog values.
void Fill(GroupBuffer& group, const Controller& c) {
  for (std::size_t slot : {kControllerGripOrientation, kControllerAimOrientation}) {
    const std::span<float> q = group.mutable_array<float>(slot);
    q[0] = q[1] = q[2] = 0.0f;
    q[3] = 1.0f;
  }
  for (std::size_t slot : {kControllerGripPosition, kControllerAimPosition}) {
    for (float& v : group.mutable_array<float>(slot)) v = 0.0f;
  }
  group.set_bool(kControllerGripIsValid, true);
  group.set_bool(kControllerAimIsValid, true);
  for (std::size_t slot : {kControllerPrimaryClick, kControllerSecondaryClick, kControllerThumbstickClick,
                           kControllerMenuClick}) {
    group.set_float(slot, 0.0);
  }
  group.set_float(kControllerThumbstickX, c.stick_x);
  group.set_float(kControllerThumbstickY, c.stick_y);
  group.set_float(kControllerSqueezeValue, c.squeeze);
  group.set_float(kControllerTriggerValue, c.trigger);
}

constexpr auto kThumbTip = static_cast<std::size_t>(HandJoint::kThumbTip);
constexpr auto kIndexTip = static_cast<std::size_t>(HandJoint::kIndexTip);

// Writes a present hand whose thumb and index tips are `distance` apart (along a diagonal, away from the origin);
// `tips_valid` false marks the thumb tip invalid. Every other joint is valid.
void FillHand(GroupBuffer& group, double distance, bool tips_valid = true) {
  const std::span<float> positions = group.mutable_array<float>(kHandJointPositions);
  for (std::size_t j = 0; j < kNumHandJoints; ++j) {
    positions[j * 3 + 0] = 0.3f;
    positions[j * 3 + 1] = 0.1f;
    positions[j * 3 + 2] = 0.2f;
  }
  positions[kIndexTip * 3 + 0] = static_cast<float>(0.3 + 0.6 * distance);
  positions[kIndexTip * 3 + 1] = static_cast<float>(0.1 + 0.8 * distance);
  const std::span<float> orientations = group.mutable_array<float>(kHandJointOrientations);
  for (std::size_t j = 0; j < kNumHandJoints; ++j) {
    for (std::size_t k = 0; k < 4; ++k) orientations[j * 4 + k] = k == 3 ? 1.0f : 0.0f;
  }
  for (float& r : group.mutable_array<float>(kHandJointRadii)) r = 0.01f;
  for (std::uint8_t& v : group.mutable_array<std::uint8_t>(kHandJointValid)) v = 1;
  if (!tips_valid) group.mutable_array<std::uint8_t>(kHandJointValid)[kThumbTip] = 0;
}

std::vector<double> Floats(const GroupBuffer& group) {
  std::vector<double> values;
  for (std::size_t i = 0; i < group.type().size(); ++i) values.push_back(group.float_at(i));
  return values;
}

std::vector<double> Command(const GroupBuffer& group) {
  const std::span<const float> command = group.array<float>(0);
  return {command.begin(), command.end()};
}

::testing::Matcher<std::vector<double>> Near(const std::vector<double>& expected, double tol) {
  std::vector<::testing::Matcher<double>> each;
  for (double e : expected) each.push_back(::testing::DoubleNear(e, tol));
  return ElementsAreArray(each);
}

// ---- GripperRetargeter ----

class GripperRetargeterTest : public ::testing::Test {
 protected:
  explicit GripperRetargeterTest(GripperRetargeterConfig config = {})
      : graph_(std::make_unique<GripperRetargeter>("gripper", std::move(config))) {}

  double Step(bool reset = false) {
    graph_.Run(reset);
    return graph_.Output("gripper_command").float_at(0);
  }
  double Trigger(double trigger, bool reset = false) {
    Fill(graph_.Input("controller_right"), {.trigger = trigger});
    return Step(reset);
  }
  double Pinch(double distance, bool tips_valid = true) {
    FillHand(graph_.Input("hand_right"), distance, tips_valid);
    return Step();
  }
  bool closed() const { return graph_.node<GripperRetargeter>().closed(); }

  OneNodeGraph graph_;
};

TEST_F(GripperRetargeterTest, PortsAreUpstreams) {
  const Node& node = graph_.node<GripperRetargeter>();
  EXPECT_THAT(node.InputNames(), ElementsAre("hand_right", "controller_right"));
  EXPECT_TRUE(node.inputs()[0].optional);
  EXPECT_TRUE(node.inputs()[1].optional);
  EXPECT_EQ(node.inputs()[0].type.name(), "hand");
  EXPECT_EQ(node.inputs()[1].type.name(), "controller");
  ASSERT_THAT(node.OutputNames(), ElementsAre("gripper_command"));
  EXPECT_FALSE(node.outputs()[0].optional);
  EXPECT_EQ(node.outputs()[0].type.name(), "gripper_command");
  EXPECT_THAT(node.outputs()[0].type.SlotNames(), ElementsAre("command"));
  EXPECT_EQ(node.outputs()[0].type.slot(0).kind(), SlotKind::kFloat);

  const GripperRetargeter left("left_gripper", {.hand_side = "left"});
  EXPECT_THAT(left.InputNames(), ElementsAre("hand_left", "controller_left"));
}

TEST_F(GripperRetargeterTest, DefaultsAreUpstreams) {
  const GripperRetargeterConfig defaults;
  EXPECT_EQ(defaults.hand_side, "right");
  EXPECT_EQ(defaults.gripper_close_meters, 0.03);
  EXPECT_EQ(defaults.gripper_open_meters, 0.05);
  EXPECT_EQ(defaults.controller_threshold, 0.5);
}

TEST_F(GripperRetargeterTest, TheTriggerClosesStrictlyAboveTheThreshold) {
  EXPECT_NEAR(Trigger(0.6), -1.0, kExact);
  EXPECT_NEAR(Trigger(0.5), 1.0, kExact) << "a trigger at the threshold is open";
  EXPECT_NEAR(Trigger(0.51), -1.0, kExact);
  EXPECT_NEAR(Trigger(0.0), 1.0, kExact);
}

TEST_F(GripperRetargeterTest, TheControllerWinsOverThePinch) {
  FillHand(graph_.Input("hand_right"), 0.01);   // a closed pinch...
  Fill(graph_.Input("controller_right"), {});  // ...but a released trigger
  EXPECT_NEAR(Step(), 1.0, kExact);
  FillHand(graph_.Input("hand_right"), 0.10);  // an open pinch, a pressed trigger
  Fill(graph_.Input("controller_right"), {.trigger = 1.0});
  EXPECT_NEAR(Step(), -1.0, kExact);
}

// Upstream's printed pinch sequence: open above 5 cm, closed below 3 cm, held in between.
TEST_F(GripperRetargeterTest, ThePinchHasHysteresis) {
  std::vector<double> commands;
  for (double d : {0.06, 0.04, 0.02, 0.04, 0.06, 0.04}) commands.push_back(Pinch(d));
  EXPECT_THAT(commands, ElementsAre(1.0, 1.0, -1.0, -1.0, 1.0, 1.0));
}

TEST_F(GripperRetargeterTest, InvalidTipsHoldTheState) {
  EXPECT_NEAR(Pinch(0.02), -1.0, kExact);
  EXPECT_NEAR(Pinch(0.10, /*tips_valid=*/false), -1.0, kExact);
  EXPECT_NEAR(Pinch(0.10), 1.0, kExact);
  EXPECT_NEAR(Pinch(0.01, /*tips_valid=*/false), 1.0, kExact);
}

// Upstream's odd-but-real behaviour: no input at all reads open, but the closed state survives.
TEST_F(GripperRetargeterTest, BothInputsAbsentEmitOpenButKeepTheClosedState) {
  EXPECT_NEAR(Trigger(1.0), -1.0, kExact);
  EXPECT_NEAR(Step(), 1.0, kExact);
  EXPECT_TRUE(closed());
  EXPECT_NEAR(Pinch(0.04), -1.0, kExact) << "inside the hysteresis band the kept state shows again";
}

// test_retargeter_reset.py 7 and 8.
TEST_F(GripperRetargeterTest, AResetOpensTheStateAndTheFrameIsStillProcessed) {
  Trigger(1.0);
  ASSERT_TRUE(closed());
  EXPECT_NEAR(Step(/*reset=*/false), 1.0, kExact);
  EXPECT_TRUE(closed()) << "without a reset the state stays closed";
  EXPECT_NEAR(Step(/*reset=*/true), 1.0, kExact);
  EXPECT_FALSE(closed()) << "a reset clears the state";
  EXPECT_NEAR(Pinch(0.04), 1.0, kExact);
  EXPECT_NEAR(Trigger(1.0, /*reset=*/true), -1.0, kExact) << "the reset frame's trigger still counts";
}

TEST_F(GripperRetargeterTest, NaNInputsDoNotCrash) {
  EXPECT_NEAR(Trigger(kNaN), 1.0, kExact) << "a NaN trigger is not above the threshold: open";
  EXPECT_NEAR(Pinch(0.02), -1.0, kExact);
  GroupBuffer& hand = graph_.Input("hand_right");
  FillHand(hand, 0.10);
  hand.mutable_array<float>(kHandJointPositions)[kThumbTip * 3] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NEAR(Step(), -1.0, kExact) << "a NaN distance is in no band: hold";
}

class GripperRetargeterCustomTest : public GripperRetargeterTest {
 protected:
  GripperRetargeterCustomTest()
      : GripperRetargeterTest(
            {.gripper_close_meters = 0.01, .gripper_open_meters = 0.08, .controller_threshold = 0.2}) {}
};

TEST_F(GripperRetargeterCustomTest, SettingsMoveTheThresholds) {
  EXPECT_NEAR(Trigger(0.25), -1.0, kExact);
  EXPECT_NEAR(Trigger(0.2), 1.0, kExact);
  EXPECT_NEAR(Pinch(0.02), 1.0, kExact);   // not below 1 cm: hold open
  EXPECT_NEAR(Pinch(0.005), -1.0, kExact);
  EXPECT_NEAR(Pinch(0.06), -1.0, kExact);  // not above 8 cm: hold closed
  EXPECT_NEAR(Pinch(0.09), 1.0, kExact);
}

TEST(GripperRetargeterConfigTest, BadSettingsNameTheNodeAndTheField) {
  EXPECT_THAT([] { GripperRetargeter("g", {.hand_side = "middle"}); },
              ThrowsMessage<tb::Error>(
                  HasSubstr("GripperRetargeter(): node 'g': hand_side must be 'left' or 'right', got 'middle'")));
  EXPECT_THAT([] { GripperRetargeter("g", {.hand_side = "Right"}); },
              ThrowsMessage<tb::Error>(HasSubstr("got 'Right'")));  // upstream does not lower-case this one
  EXPECT_THAT([] { GripperRetargeter("g", {.controller_threshold = kNaN}); },
              ThrowsMessage<tb::Error>(HasSubstr("node 'g': controller_threshold must be finite, got nan")));
  EXPECT_THAT([] { GripperRetargeter("g", {.gripper_open_meters = std::numeric_limits<double>::infinity()}); },
              ThrowsMessage<tb::Error>(HasSubstr("gripper_open_meters must be finite")));
}

// ---- TriHandMotionControllerRetargeter ----

const std::vector<std::string> kTriHandJoints = {"thumb_rotation", "thumb_proximal",  "thumb_distal", "index_proximal",
                                                 "index_distal",   "middle_proximal", "middle_distal"};

std::vector<double> RunTriHand(const std::string& side, const Controller& controller) {
  OneNodeGraph graph(std::make_unique<TriHandMotionControllerRetargeter>(
      "hand", TriHandMotionControllerConfig{.hand_joint_names = kTriHandJoints, .controller_side = side}));
  Fill(graph.Input("controller_" + side), controller);
  graph.Run();
  return Floats(graph.Output("hand_joints"));
}

TEST(TriHandMotionControllerRetargeterTest, PortsAreUpstreams) {
  const TriHandMotionControllerRetargeter right(
      "hand", {.hand_joint_names = kTriHandJoints, .controller_side = "right"});
  EXPECT_THAT(right.InputNames(), ElementsAre("controller_right"));
  EXPECT_TRUE(right.inputs()[0].optional);
  ASSERT_THAT(right.OutputNames(), ElementsAre("hand_joints"));
  EXPECT_FALSE(right.outputs()[0].optional);
  EXPECT_EQ(right.outputs()[0].type.name(), "hand_joints_right");
  EXPECT_EQ(right.outputs()[0].type.SlotNames(), kTriHandJoints);
  EXPECT_TRUE(right.outputs()[0].type.has_named_slots());

  const TriHandMotionControllerRetargeter left("hand", {.hand_joint_names = kTriHandJoints});
  EXPECT_EQ(left.controller_side(), "left") << "upstream's default side";
  EXPECT_THAT(left.InputNames(), ElementsAre("controller_left"));
  EXPECT_EQ(left.outputs()[0].type.name(), "hand_joints_left");
}

// Upstream's printed values.
TEST(TriHandMotionControllerRetargeterTest, TheVerifiedExamples) {
  EXPECT_THAT(RunTriHand("right", {.trigger = 1.0}), Near({-0.5, -0.4, -0.7, 1, 1, 0, 0}, kFloat32Tol));
  EXPECT_THAT(RunTriHand("left", {.trigger = 1.0}), Near({-0.5, 0.4, 0.7, -1, -1, 0, 0}, kFloat32Tol));
  EXPECT_THAT(RunTriHand("right", {.trigger = 0.6, .squeeze = 0.2}),
              Near({-0.2, -0.24, -0.42, 0.6, 0.6, 0.2, 0.2}, kFloat32Tol));
}

// Upstream's actual formula (the docs suggest a per-hand sign): 0.5 (s - t) on both hands.
TEST(TriHandMotionControllerRetargeterTest, ThumbRotationIsTheSameOnBothHands) {
  const std::vector<double> left = RunTriHand("left", {.trigger = 0.2, .squeeze = 0.8});
  const std::vector<double> right = RunTriHand("right", {.trigger = 0.2, .squeeze = 0.8});
  EXPECT_NEAR(left[0], 0.3, kFloat32Tol);
  EXPECT_NEAR(right[0], 0.3, kFloat32Tol);
  for (std::size_t i = 1; i < kTriHandNumDofs; ++i) EXPECT_NEAR(left[i], -right[i], kExact) << "DOF " << i;
  EXPECT_THAT(right, Near({0.3, -0.32, -0.56, 0.2, 0.2, 0.8, 0.8}, kFloat32Tol));
}

TEST(TriHandMotionControllerRetargeterTest, ValuesAreFloat32AsUpstreams) {
  for (double v : RunTriHand("right", {.trigger = 0.6, .squeeze = 0.2})) {
    EXPECT_EQ(static_cast<double>(static_cast<float>(v)), v) << v << " is not a float32 value";
  }
}

TEST(TriHandMotionControllerRetargeterTest, AnAbsentControllerZeroesEveryJoint) {
  OneNodeGraph graph(std::make_unique<TriHandMotionControllerRetargeter>(
      "hand", TriHandMotionControllerConfig{.hand_joint_names = kTriHandJoints, .controller_side = "right"}));
  Fill(graph.Input("controller_right"), {.trigger = 1.0, .squeeze = 1.0});
  graph.Run();
  graph.Run();
  EXPECT_THAT(Floats(graph.Output("hand_joints")), ElementsAre(0, 0, 0, 0, 0, 0, 0));
}

TEST(TriHandMotionControllerRetargeterTest, FewerNamesTakeTheFirstDofs) {
  OneNodeGraph graph(std::make_unique<TriHandMotionControllerRetargeter>(
      "hand", TriHandMotionControllerConfig{.hand_joint_names = {"a", "b", "c"}, .controller_side = "right"}));
  Fill(graph.Input("controller_right"), {.trigger = 1.0});
  graph.Run();
  EXPECT_THAT(Floats(graph.Output("hand_joints")), Near({-0.5, -0.4, -0.7}, kFloat32Tol));
}

TEST(TriHandMotionControllerRetargeterTest, TheSideIsCaseInsensitive) {
  const TriHandMotionControllerRetargeter node("hand",
                                                {.hand_joint_names = kTriHandJoints, .controller_side = "RiGhT"});
  EXPECT_EQ(node.controller_side(), "right");
  EXPECT_FALSE(node.is_left());
  EXPECT_THAT(node.InputNames(), ElementsAre("controller_right"));
  EXPECT_EQ(node.outputs()[0].type.name(), "hand_joints_right");
}

TEST(TriHandMotionControllerRetargeterTest, NaNReadsReleasedAndInfinityDoesNotCrash) {
  EXPECT_THAT(RunTriHand("right", {.trigger = kNaN, .squeeze = 0.5}), Near({0.25, -0.2, -0.35, 0, 0, 0.5, 0.5},
                                                                           kFloat32Tol));
  const std::vector<double> inf = RunTriHand("left", {.trigger = std::numeric_limits<double>::infinity()});
  EXPECT_EQ(inf[3], -std::numeric_limits<double>::infinity());
}

TEST(TriHandMotionControllerRetargeterTest, BadConfigurationsNameTheNode) {
  EXPECT_THAT(
      [] {
        TriHandMotionControllerRetargeter("hand", {.hand_joint_names = kTriHandJoints, .controller_side = "middle"});
      },
              ThrowsMessage<tb::Error>(HasSubstr(
                  "TriHandMotionControllerRetargeter(): node 'hand': controller_side must be 'left' or 'right', got "
                  "'middle'")));
  std::vector<std::string> eight = kTriHandJoints;
  eight.push_back("ring_proximal");
  EXPECT_THAT([&] { TriHandMotionControllerRetargeter("hand", {.hand_joint_names = eight}); },
              ThrowsMessage<tb::Error>(HasSubstr("node 'hand': hand_joint_names has 8 names but the TriHand has 7 "
                                                 "DOFs; these would never be set: [ring_proximal]")));
  EXPECT_THAT([] { TriHandMotionControllerRetargeter("hand", {}); },
              ThrowsMessage<tb::Error>(HasSubstr("node 'hand': hand_joint_names is empty")));
  EXPECT_THAT([] { TriHandMotionControllerRetargeter("hand", {.hand_joint_names = {"a", "b", "a"}}); },
              ThrowsMessage<tb::Error>(HasSubstr("node 'hand': joint 'a' is listed twice in hand_joint_names")));
}

// ---- TriHandBiManualMotionControllerRetargeter ----

std::vector<std::string> Prefixed(const std::string& prefix) {
  std::vector<std::string> names;
  for (const std::string& joint : kTriHandJoints) names.push_back(prefix + joint);
  return names;
}

TEST(TriHandBiManualMotionControllerRetargeterTest, TargetsComeFromEitherHand) {
  // The configs' sides are wrong on purpose: the bimanual node forces them.
  auto node = std::make_unique<TriHandBiManualMotionControllerRetargeter>(
      "hands", TriHandMotionControllerConfig{.hand_joint_names = Prefixed("left_"), .controller_side = "right"},
      TriHandMotionControllerConfig{.hand_joint_names = Prefixed("right_"), .controller_side = "left"},
      std::vector<std::string>{"right_index_proximal", "left_index_proximal", "left_thumb_distal",
                               "right_thumb_rotation"});
  EXPECT_EQ(node->left().name(), "hands_left");
  EXPECT_EQ(node->right().name(), "hands_right");
  EXPECT_TRUE(node->left().is_left());
  EXPECT_FALSE(node->right().is_left());
  EXPECT_THAT(node->InputNames(), ElementsAre("controller_left", "controller_right"));
  EXPECT_EQ(node->outputs()[0].type.name(), "hand_joints_bimanual");
  EXPECT_THAT(node->outputs()[0].type.SlotNames(),
              ElementsAre("right_index_proximal", "left_index_proximal", "left_thumb_distal", "right_thumb_rotation"));

  OneNodeGraph graph(std::move(node));
  Fill(graph.Input("controller_left"), {.trigger = 1.0});
  Fill(graph.Input("controller_right"), {.trigger = 0.6, .squeeze = 0.2});
  graph.Run();
  EXPECT_THAT(Floats(graph.Output("hand_joints")), Near({0.6, -1.0, 0.7, -0.2}, kFloat32Tol));

  Fill(graph.Input("controller_right"), {.trigger = 1.0});  // the left controller is absent: its joints read 0
  graph.Run();
  EXPECT_THAT(Floats(graph.Output("hand_joints")), Near({1.0, 0.0, 0.0, -0.5}, kFloat32Tol));
}

TEST(TriHandBiManualMotionControllerRetargeterTest, ANameOfBothHandsIsTheLeftOne) {
  OneNodeGraph graph(std::make_unique<TriHandBiManualMotionControllerRetargeter>(
      "hands", TriHandMotionControllerConfig{.hand_joint_names = kTriHandJoints},
      TriHandMotionControllerConfig{.hand_joint_names = kTriHandJoints}, std::vector<std::string>{"index_distal"}));
  Fill(graph.Input("controller_left"), {.trigger = 1.0});
  Fill(graph.Input("controller_right"), {.trigger = 1.0});
  graph.Run();
  EXPECT_THAT(Floats(graph.Output("hand_joints")), Near({-1.0}, kFloat32Tol));
}

TEST(TriHandBiManualMotionControllerRetargeterTest, UnmappedTargetsAreRefusedAndListed) {
  EXPECT_THAT(
      [] {
        TriHandBiManualMotionControllerRetargeter("hands", {.hand_joint_names = Prefixed("l_")},
                                                  {.hand_joint_names = Prefixed("r_")},
                                                  {"l_index_distal", "wrist", "r_index_distal", "elbow"});
      },
      ThrowsMessage<tb::Error>(HasSubstr("TriHandBiManualMotionControllerRetargeter(): node 'hands': "
                                         "target_joint_names [wrist, elbow] are in neither the left nor the right "
                                         "hand_joint_names")));
  EXPECT_THAT(
      [] {
        TriHandBiManualMotionControllerRetargeter("hands", {.hand_joint_names = Prefixed("l_")},
                                                  {.hand_joint_names = Prefixed("r_")}, {});
      },
      ThrowsMessage<tb::Error>(HasSubstr("node 'hands': target_joint_names is empty")));
  EXPECT_THAT(
      [] {
        TriHandBiManualMotionControllerRetargeter("hands", {.hand_joint_names = {"a"}}, {.hand_joint_names = {"b"}},
                                                  {"a", "b", "a"});
      },
      ThrowsMessage<tb::Error>(HasSubstr("joint 'a' is listed twice in target_joint_names")));
}

TEST(TriHandBiManualMotionControllerRetargeterTest, ChildErrorsNameTheChild) {
  std::vector<std::string> eight = kTriHandJoints;
  eight.push_back("extra");
  EXPECT_THAT(
      [&] {
        TriHandBiManualMotionControllerRetargeter("hands", {.hand_joint_names = kTriHandJoints},
                                                  {.hand_joint_names = eight}, {"index_distal"});
      },
      ThrowsMessage<tb::Error>(HasSubstr("TriHandMotionControllerRetargeter(): node 'hands_right': hand_joint_names "
                                         "has 8 names")));
}

// ---- LocomotionFixedRootCmdRetargeter ----

TEST(LocomotionFixedRootCmdRetargeterTest, EmitsStandStillAtTheHipHeight) {
  OneNodeGraph graph(std::make_unique<LocomotionFixedRootCmdRetargeter>("stand"));
  EXPECT_TRUE(graph.graph().leaf_inputs().empty()) << "no inputs: nothing to feed";
  const Node& node = graph.node<LocomotionFixedRootCmdRetargeter>();
  ASSERT_THAT(node.OutputNames(), ElementsAre("root_command"));
  EXPECT_EQ(node.outputs()[0].type.name(), "root_command");
  EXPECT_THAT(node.outputs()[0].type.SlotNames(), ElementsAre("command"));
  EXPECT_EQ(node.outputs()[0].type.slot(0).DescribeType(), "float32[4]");
  graph.Run();
  EXPECT_THAT(Command(graph.Output("root_command")), Near({0, 0, 0, 0.72}, kFloat32Tol));

  OneNodeGraph low(std::make_unique<LocomotionFixedRootCmdRetargeter>("stand",
                                                                      LocomotionFixedRootCmdRetargeterConfig{0.5}));
  low.Run(/*reset=*/true);
  EXPECT_THAT(Command(low.Output("root_command")), ElementsAre(0, 0, 0, 0.5));
  EXPECT_THAT([] { LocomotionFixedRootCmdRetargeter("stand", {.hip_height = kNaN}); },
              ThrowsMessage<tb::Error>(HasSubstr(
                  "LocomotionFixedRootCmdRetargeter(): node 'stand': hip_height must be finite, got nan")));
}

// ---- LocomotionRootCmdRetargeter ----

class LocomotionRootCmdRetargeterTest : public ::testing::Test {
 protected:
  explicit LocomotionRootCmdRetargeterTest(LocomotionRootCmdRetargeterConfig config = {})
      : graph_(std::make_unique<LocomotionRootCmdRetargeter>("walk", config)) {}

  /// One frame; a controller is absent when not given.
  std::vector<double> Step(const Controller* left, const Controller* right, bool reset = false) {
    if (left != nullptr) Fill(graph_.Input("controller_left"), *left);
    if (right != nullptr) Fill(graph_.Input("controller_right"), *right);
    graph_.Run(reset);
    return Command(graph_.Output("root_command"));
  }
  double hip() const { return graph_.node<LocomotionRootCmdRetargeter>().hip_height(); }

  OneNodeGraph graph_;
};

TEST_F(LocomotionRootCmdRetargeterTest, PortsAndDefaultsAreUpstreams) {
  const LocomotionRootCmdRetargeterConfig defaults;
  EXPECT_EQ(defaults.initial_hip_height, 0.72);
  EXPECT_EQ(defaults.movement_scale, 0.5);
  EXPECT_EQ(defaults.rotation_scale, 0.35);
  EXPECT_EQ(defaults.dt, 1.0 / 60.0);
  const Node& node = graph_.node<LocomotionRootCmdRetargeter>();
  EXPECT_THAT(node.InputNames(), ElementsAre("controller_left", "controller_right"));
  EXPECT_TRUE(node.inputs()[0].optional && node.inputs()[1].optional);
  EXPECT_THAT(node.OutputNames(), ElementsAre("root_command"));
  EXPECT_THAT(node.outputs()[0].type.SlotNames(), ElementsAre("command"));
}

// Upstream's printed example: L(x 0.5, y 1), R(x 0.4, y 1).
TEST_F(LocomotionRootCmdRetargeterTest, TheVerifiedExample) {
  const Controller left{.stick_x = 0.5, .stick_y = 1.0};
  const Controller right{.stick_x = 0.4, .stick_y = 1.0};
  EXPECT_THAT(Step(&left, &right), Near({0.5, -0.25, -0.4, 0.7258333}, kPrintedTol));
}

TEST_F(LocomotionRootCmdRetargeterTest, TheHipHeightIsClampedToItsRange) {
  const Controller up{.stick_y = 1.0};
  const Controller down{.stick_y = -1.0};
  std::vector<double> command;
  for (int k = 0; k < 200; ++k) command = Step(nullptr, &up);
  EXPECT_NEAR(command[3], 1.0, kExact);
  for (int k = 0; k < 1000; ++k) command = Step(nullptr, &down);
  EXPECT_NEAR(command[3], 0.4, kFloat32Tol);
  EXPECT_NEAR(hip(), 0.4, kExact);
}

TEST_F(LocomotionRootCmdRetargeterTest, AbsentControllersReadZeroAndHoldTheHip) {
  const Controller up{.stick_y = 1.0};
  Step(nullptr, &up);
  const double held = hip();
  EXPECT_THAT(Step(nullptr, nullptr), Near({0, 0, 0, held}, kFloat32Tol));
  EXPECT_NEAR(hip(), held, kExact);
}

class LocomotionRootCmdRetargeterScaleTest : public LocomotionRootCmdRetargeterTest {
 protected:
  LocomotionRootCmdRetargeterScaleTest()
      : LocomotionRootCmdRetargeterTest({.movement_scale = 2.0, .rotation_scale = 3.0, .dt = 0.01}) {}
};

// Upstream's actual behaviour: rotation_scale is the hip-height rate; the yaw rate −right_x is unscaled.
TEST_F(LocomotionRootCmdRetargeterScaleTest, RotationScaleScalesTheHipRateNotTheYaw) {
  const Controller left{.stick_x = -0.25, .stick_y = 0.5};
  const Controller right{.stick_x = 0.5, .stick_y = 1.0};
  EXPECT_THAT(Step(&left, &right), Near({1.0, 0.5, -0.5, 0.72 + 0.03}, kFloat32Tol));
  EXPECT_NEAR(hip(), 0.75, kDoubleTol);
}

class LocomotionRootCmdRetargeterResetTest : public LocomotionRootCmdRetargeterTest {
 protected:
  // One full right-stick frame takes the hip from 0.72 to 0.95.
  LocomotionRootCmdRetargeterResetTest() : LocomotionRootCmdRetargeterTest({.rotation_scale = 0.23, .dt = 1.0}) {}
};

// test_retargeter_reset.py 1 and 2.
TEST_F(LocomotionRootCmdRetargeterResetTest, AResetRestoresTheInitialHipHeight) {
  const Controller up{.stick_y = 1.0};
  Step(nullptr, &up);
  ASSERT_NEAR(hip(), 0.95, kDoubleTol);
  EXPECT_NEAR(Step(nullptr, nullptr)[3], 0.95, kFloat32Tol) << "absent controllers do not move it";
  EXPECT_NEAR(Step(nullptr, nullptr, /*reset=*/true)[3], 0.72, kFloat32Tol);
  EXPECT_NEAR(hip(), 0.72, kExact);
  EXPECT_NEAR(Step(nullptr, &up, /*reset=*/true)[3], 0.95, kFloat32Tol) << "the reset frame is still processed";
}

TEST_F(LocomotionRootCmdRetargeterTest, NaNSticksReadCentred) {
  const Controller nan_left{.stick_x = kNaN, .stick_y = kNaN};
  const Controller nan_right{.stick_x = kNaN, .stick_y = kNaN};
  EXPECT_THAT(Step(&nan_left, &nan_right), Near({0, 0, 0, 0.72}, kFloat32Tol));
  EXPECT_NEAR(hip(), 0.72, kExact);
}

TEST(LocomotionRootCmdRetargeterConfigTest, BadSettingsNameTheNodeAndTheField) {
  EXPECT_THAT([] { LocomotionRootCmdRetargeter("walk", {.dt = kNaN}); },
              ThrowsMessage<tb::Error>(HasSubstr("LocomotionRootCmdRetargeter(): node 'walk': dt must be finite, "
                                                 "got nan")));
  EXPECT_THAT([] { LocomotionRootCmdRetargeter("walk", {.rotation_scale = -std::numeric_limits<double>::infinity()}); },
              ThrowsMessage<tb::Error>(HasSubstr("rotation_scale must be finite, got -inf")));
}

// ---- FootPedalRootCmdRetargeter ----

struct PedalCase {
  double left;
  double right;
  double rudder;
  std::vector<double> command;
};

std::vector<double> RunPedals(OneNodeGraph& graph, double left, double right, double rudder) {
  GroupBuffer& pedals = graph.Input("pedals");
  pedals.set_float(kPedalLeftPedal, left);
  pedals.set_float(kPedalRightPedal, right);
  pedals.set_float(kPedalRudder, rudder);
  graph.Run();
  return Command(graph.Output("root_command"));
}

TEST(FootPedalRootCmdRetargeterTest, PortsAndDefaultsAreUpstreams) {
  const FootPedalRootCmdRetargeterConfig d;
  EXPECT_EQ(d.max_linear_vel_mps, 1.0);
  EXPECT_EQ(d.max_angular_vel_radps, 1.0);
  EXPECT_EQ(d.min_squat_pos, 0.4);
  EXPECT_EQ(d.max_squat_pos, 0.72);
  EXPECT_EQ(d.deadzone_threshold, 0.05);
  EXPECT_EQ(d.yaw_rudder_threshold, 0.1);
  EXPECT_EQ(d.strafe_rudder_threshold, 0.2);
  EXPECT_EQ(d.strafe_pedal_pressed_threshold, 0.1);
  EXPECT_EQ(d.mode, FootPedalMode::kHorizontal);
  const FootPedalRootCmdRetargeter node("pedal");
  EXPECT_THAT(node.InputNames(), ElementsAre("pedals"));
  EXPECT_TRUE(node.inputs()[0].optional);
  EXPECT_EQ(node.inputs()[0].type.name(), "generic_3axis_pedal");
  EXPECT_THAT(node.OutputNames(), ElementsAre("root_command"));
  EXPECT_THAT(node.outputs()[0].type.SlotNames(), ElementsAre("command"));
  EXPECT_EQ(FootPedalModeName(FootPedalMode::kVertical), "vertical");
  EXPECT_EQ(ParseFootPedalMode("horizontal"), FootPedalMode::kHorizontal);
  EXPECT_EQ(ParseFootPedalMode("diagonal"), std::nullopt);
}

// Upstream's printed horizontal-mode table.
TEST(FootPedalRootCmdRetargeterTest, HorizontalModeTable) {
  OneNodeGraph graph(std::make_unique<FootPedalRootCmdRetargeter>("pedal"));
  const std::vector<PedalCase> cases = {
      {0, 0.5, 0, {0.5, 0, 0, 0.72}},      {0.5, 0, 0, {-0.5, 0, 0, 0.72}},   {0, 0.5, 0.3, {0, 0.15, 0, 0.72}},
      {0, 0.5, 0.15, {0.5, 0, 0, 0.72}},   {0, 0, 0.15, {0, 0, 0.15, 0.72}},  {0, 0, 0.05, {0, 0, 0, 0.72}},
      {0, 0.08, 0.5, {0.08, 0, 0.5, 0.72}}, {0, 2, 0, {1, 0, 0, 0.72}},       {0, 0.3, -0.9, {0, -0.27, 0, 0.72}},
  };
  for (const PedalCase& c : cases) {
    EXPECT_THAT(RunPedals(graph, c.left, c.right, c.rudder), Near(c.command, kFloat32Tol))
        << "pedals (" << c.left << ", " << c.right << ", " << c.rudder << ")";
  }
}

// Upstream's printed vertical-mode table, plus a pressed (unused) right pedal suppressing yaw.
TEST(FootPedalRootCmdRetargeterTest, VerticalModeTable) {
  OneNodeGraph graph(
      std::make_unique<FootPedalRootCmdRetargeter>("pedal",
                                                   FootPedalRootCmdRetargeterConfig{.mode = FootPedalMode::kVertical}));
  const std::vector<PedalCase> cases = {
      {0.5, 0, 0, {0, 0, 0, 0.56}},     {1, 0, 0, {0, 0, 0, 0.4}},         {0.5, 0, 0.5, {0, 0.25, 0, 0.56}},
      {0, 0.9, 0, {0, 0, 0, 0.72}},     {0.03, 0, 0.5, {0, 0, 0.5, 0.72}}, {0, 0.9, 0.15, {0, 0, 0, 0.72}},
      {2, 0, 0, {0, 0, 0, 0.4}},
  };
  for (const PedalCase& c : cases) {
    EXPECT_THAT(RunPedals(graph, c.left, c.right, c.rudder), Near(c.command, kFloat32Tol))
        << "pedals (" << c.left << ", " << c.right << ", " << c.rudder << ")";
  }
}

TEST(FootPedalRootCmdRetargeterTest, AbsentPedalsStandAtTheMaximumSquat) {
  OneNodeGraph graph(std::make_unique<FootPedalRootCmdRetargeter>(
      "pedal", FootPedalRootCmdRetargeterConfig{.max_squat_pos = 0.8, .mode = FootPedalMode::kVertical}));
  RunPedals(graph, 1, 0, 0);
  graph.Run();
  EXPECT_THAT(Command(graph.Output("root_command")), Near({0, 0, 0, 0.8}, kFloat32Tol));
}

TEST(FootPedalRootCmdRetargeterTest, SettingsScaleAndClip) {
  OneNodeGraph graph(std::make_unique<FootPedalRootCmdRetargeter>(
      "pedal", FootPedalRootCmdRetargeterConfig{.max_linear_vel_mps = 2.0,
                                                .max_angular_vel_radps = 0.5,
                                                .deadzone_threshold = 0.2,
                                                .yaw_rudder_threshold = 0.3,
                                                .strafe_rudder_threshold = 0.4,
                                                .strafe_pedal_pressed_threshold = 0.25}));
  EXPECT_THAT(RunPedals(graph, 0, 0.5, 0), Near({1.0, 0, 0, 0.72}, kFloat32Tol));
  EXPECT_THAT(RunPedals(graph, 0, 0.15, 0), Near({0, 0, 0, 0.72}, kFloat32Tol)) << "inside the deadzone";
  EXPECT_THAT(RunPedals(graph, 0, 3, 0), Near({2.0, 0, 0, 0.72}, kFloat32Tol));
  EXPECT_THAT(RunPedals(graph, 0, 0, 0.9), Near({0, 0, 0.45, 0.72}, kFloat32Tol));
  EXPECT_THAT(RunPedals(graph, 0, 0, -2), Near({0, 0, -0.5, 0.72}, kFloat32Tol));
  EXPECT_THAT(RunPedals(graph, 0, 0, 0.25), Near({0, 0, 0, 0.72}, kFloat32Tol)) << "below the yaw threshold";
  EXPECT_THAT(RunPedals(graph, 0, 0.5, 0.5), Near({0, 0.5, 0, 0.72}, kFloat32Tol)) << "strafe: 0.5 · 2 · 0.5";
  EXPECT_THAT(RunPedals(graph, 0, 0.24, 0.5), Near({0.48, 0, 0.25, 0.72}, kFloat32Tol))
      << "not pressed: yaw 0.5 · 0.5";
}

TEST(FootPedalRootCmdRetargeterTest, NaNPedalsReadReleased) {
  OneNodeGraph graph(std::make_unique<FootPedalRootCmdRetargeter>("pedal"));
  EXPECT_THAT(RunPedals(graph, kNaN, kNaN, kNaN), Near({0, 0, 0, 0.72}, kFloat32Tol));
  EXPECT_THAT(RunPedals(graph, 0, kNaN, 0.5), Near({0, 0, 0.5, 0.72}, kFloat32Tol));
}

TEST(FootPedalRootCmdRetargeterTest, BadSettingsNameTheNodeAndTheField) {
  EXPECT_THAT([] { FootPedalRootCmdRetargeter("pedal", {.strafe_rudder_threshold = kNaN}); },
              ThrowsMessage<tb::Error>(HasSubstr(
                  "FootPedalRootCmdRetargeter(): node 'pedal': strafe_rudder_threshold must be finite, got nan")));
  EXPECT_THAT([] { FootPedalRootCmdRetargeter("pedal", {.max_squat_pos = std::numeric_limits<double>::infinity()}); },
              ThrowsMessage<tb::Error>(HasSubstr("max_squat_pos must be finite, got inf")));
}

// ---- SO101GripperRetargeter ----

// test_so101_retargeters.py, gripper math 1-5, and the printed values.
TEST(So101GripperRetargeterTest, TriggerToClosedness) {
  EXPECT_NEAR(So101TriggerToClosedness(0.0), 0.0, kExact);
  EXPECT_NEAR(So101TriggerToClosedness(1.0), 1.0, kExact);
  EXPECT_NEAR(So101TriggerToClosedness(0.05), 0.0, kExact) << "the deadzone";
  EXPECT_NEAR(So101TriggerToClosedness(0.04), 0.0, kExact) << "the deadzone";
  const double half = So101TriggerToClosedness(0.5);
  EXPECT_GT(half, 0.4);
  EXPECT_LT(half, 0.6);
  EXPECT_GT(half, So101TriggerToClosedness(0.0));
  EXPECT_LT(half, So101TriggerToClosedness(1.0));
  EXPECT_NEAR(half, 0.4736842, kPrintedTol);
  EXPECT_NEAR(So101TriggerToClosedness(-0.5), 0.0, kExact);
  EXPECT_NEAR(So101TriggerToClosedness(1.5), 1.0, kExact);
  EXPECT_NEAR(So101TriggerToClosedness(0.06), 0.0105263, kPrintedTol);
  EXPECT_NEAR(So101TriggerToClosedness(0.525), 0.5, kDoubleTol);
  EXPECT_NEAR(So101TriggerToClosedness(0.9), 0.8947368, kPrintedTol);
  EXPECT_NEAR(So101TriggerToClosedness(kNaN), 0.0, kExact) << "NaN reads open";
  EXPECT_NEAR(So101TriggerToClosedness(std::numeric_limits<double>::infinity()), 1.0, kExact);
}

class So101GripperRetargeterGraphTest : public ::testing::Test {
 protected:
  So101GripperRetargeterGraphTest() : graph_(std::make_unique<SO101GripperRetargeter>("jaw")) {}

  double Step(const Controller* controller, bool reset = false, ExecutionState state = ExecutionState::kRunning) {
    if (controller != nullptr) Fill(graph_.Input("controller_right"), *controller);
    graph_.Run(reset, state);
    return graph_.Output("gripper_command").float_at(0);
  }

  OneNodeGraph graph_;
};

// Gripper compute 6: the output spec.
TEST_F(So101GripperRetargeterGraphTest, PortsAreUpstreams) {
  const SO101GripperRetargeter& node = graph_.node<SO101GripperRetargeter>();
  EXPECT_THAT(node.InputNames(), ElementsAre("controller_right"));
  EXPECT_TRUE(node.inputs()[0].optional);
  EXPECT_EQ(node.inputs()[0].type.name(), "controller");
  EXPECT_THAT(node.OutputNames(), ElementsAre("gripper_command"));
  EXPECT_FALSE(node.outputs()[0].optional);
  EXPECT_EQ(node.outputs()[0].type.name(), "gripper_command");
  EXPECT_THAT(node.outputs()[0].type.SlotNames(), ElementsAre("gripper_value"));
  EXPECT_EQ(node.outputs()[0].type.slot(0).kind(), SlotKind::kFloat);

  const SO101GripperRetargeter left("jaw", "controller_left");
  EXPECT_THAT(left.InputNames(), ElementsAre("controller_left"));
}

// Gripper compute 7-10.
TEST_F(So101GripperRetargeterGraphTest, TracksHoldsAndResets) {
  const Controller pressed{.trigger = 1.0};
  const Controller released{.trigger = 0.0};
  EXPECT_NEAR(Step(&pressed), 1.0, kExact);
  EXPECT_NEAR(Step(&released), 0.0, kExact);
  EXPECT_NEAR(Step(&pressed), 1.0, kExact);
  EXPECT_NEAR(Step(nullptr), 1.0, kExact) << "an absent frame holds";
  EXPECT_NEAR(Step(nullptr, /*reset=*/true), 0.0, kExact) << "a reset opens, even with the input absent";
  EXPECT_NEAR(graph_.node<SO101GripperRetargeter>().last_closedness(), 0.0, kExact);
  const Controller half{.trigger = 0.5};
  EXPECT_NEAR(Step(&half, /*reset=*/true), 0.4736842, kPrintedTol) << "the reset frame is still processed";
}

TEST_F(So101GripperRetargeterGraphTest, TheExecutionStateIsIgnored) {
  const Controller pressed{.trigger = 1.0};
  for (ExecutionState state : {ExecutionState::kStopped, ExecutionState::kPaused, ExecutionState::kUnknown}) {
    EXPECT_NEAR(Step(&pressed, false, state), 1.0, kExact);
    EXPECT_NEAR(Step(nullptr, false, state), 1.0, kExact);
  }
}

TEST_F(So101GripperRetargeterGraphTest, ANaNTriggerReadsOpen) {
  const Controller pressed{.trigger = 1.0};
  const Controller nan{.trigger = kNaN};
  Step(&pressed);
  EXPECT_NEAR(Step(&nan), 0.0, kExact);
}

TEST(So101GripperRetargeterConfigTest, AnEmptyInputDeviceIsRefused) {
  EXPECT_THAT([] { SO101GripperRetargeter("jaw", ""); },
              ThrowsMessage<tb::Error>(HasSubstr("SO101GripperRetargeter(): node 'jaw': input_device is empty")));
}

}  // namespace
}  // namespace tb::retarget
