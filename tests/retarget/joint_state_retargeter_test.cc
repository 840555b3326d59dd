// JointStateRetargeter joint mode: upstream's test_joint_state_retargeter.py joint-mode and pipeline scenarios
// (NVIDIA/IsaacTeleop@eb2cbd57:src/core/retargeting_engine_tests/python/), further cases whose expected values
// come from running upstream's code, and teleopbench's stricter configuration checks.

#include "retarget/graph/parameter_state.h"
#include "retarget/nodes/joint_state_retargeter.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"
#include "retarget/graph/graph.h"
#include "retarget/nodes/joint_state_source.h"
#include "retarget/nodes/so101_pipelines.h"
#include "retarget/nodes/tensor_reorderer.h"
#include "tests/retarget/joint_state_test_util.h"

namespace tb::retarget {
namespace {

using ::testing::AllOf;
using ::testing::ElementsAre;
using ::testing::ElementsAreArray;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using testing::FillFrame;
using testing::kSo101Joints;

constexpr double kExact = 0.0;             // affine maps of short decimals, compared bit for bit where upstream does
constexpr double kAffineTol = 1e-12;       // a*b+c in double
constexpr double kFloat32ActionTol = 1e-6;  // the action is float32, as upstream's (pytest.approx 1e-6)

ComputeContext Running(bool reset = false) { return {GraphTime{0, 0}, reset, ExecutionState::kRunning}; }

// A graph of one JointStateRetargeter fed from outside, so each test controls its "joints" input directly.
class RetargeterGraph {
 public:
  explicit RetargeterGraph(JointStateRetargeterConfig config) {
    GraphBuilder builder;
    NodeHandle handle = builder.Add<JointStateRetargeter>("leader", JointStateRetargeterMode::kJoint, std::move(config));
    node_ = &handle.mutable_node();
    graph_ = std::make_unique<Graph>(
        std::move(builder).Build(OutputCombiner({{"targets", handle.Output("joint_targets")}})));
    joints_ = graph_->FindLeafInput("leader", "joints");
  }
  /// Runs one frame; an empty `values` means the joints input is absent.
  std::vector<double> Run(const std::vector<double>& values, ComputeContext context = Running()) {
    GroupBuffer& joints = graph_->leaf_input(joints_);
    for (std::size_t i = 0; i < values.size(); ++i) joints.set_float(i, values[i]);
    graph_->Compute(context);
    const GroupBuffer& out = graph_->output("targets");
    std::vector<double> result;
    for (std::size_t i = 0; i < out.type().size(); ++i) result.push_back(out.float_at(i));
    return result;
  }
  ParameterState& parameters() { return *node_->parameter_state(); }
  const GroupType& output_type() const { return graph_->output("targets").type(); }

 private:
  std::unique_ptr<Graph> graph_;
  LeafInputId joints_;
  Node* node_;
};

TEST(JointStateRetargeterTest, OutputSpecMatchesTargetJoints) {
  JointStateRetargeter retargeter("leader", JointStateRetargeterMode::kJoint, {.device_joints = kSo101Joints});
  ASSERT_EQ(retargeter.outputs().size(), 1u);
  EXPECT_EQ(retargeter.outputs()[0].name, "joint_targets");
  EXPECT_FALSE(retargeter.outputs()[0].optional);
  EXPECT_EQ(retargeter.outputs()[0].type.SlotNames(), kSo101Joints);
  EXPECT_TRUE(retargeter.inputs()[0].optional);
}

TEST(JointStateRetargeterTest, IdentityMirror) {
  RetargeterGraph graph({.device_joints = kSo101Joints, .target_joints = kSo101Joints});
  EXPECT_THAT(graph.Run({0.1, 0.2, 0.3, 0.4, 0.5, 0.6}, Running(/*reset=*/true)),
              ElementsAre(0.1, 0.2, 0.3, 0.4, 0.5, 0.6));
}

TEST(JointStateRetargeterTest, AffineScaleOffsetSign) {
  RetargeterGraph graph({.device_joints = {"a", "b"}, .scale = {{"a", 2.0}}, .offset = {{"b", 0.5}},
                         .sign = {{"a", -1.0}}});
  const std::vector<double> out = graph.Run({0.3, 0.4});
  EXPECT_NEAR(out[0], -0.6, kAffineTol);
  EXPECT_NEAR(out[1], 0.9, kAffineTol);
}

TEST(JointStateRetargeterTest, NameRemap) {
  RetargeterGraph graph({.device_joints = {"lead_a", "lead_b"}, .target_joints = {"robot_a", "robot_b"},
                         .joint_map = {{"lead_a", "robot_a"}, {"lead_b", "robot_b"}}});
  EXPECT_EQ(graph.output_type().SlotNames(), (std::vector<std::string>{"robot_a", "robot_b"}));
  EXPECT_THAT(graph.Run({0.7, -0.2}), ElementsAre(0.7, -0.2));
}

TEST(JointStateRetargeterTest, FirstMappingWinsAndADeviceJointMayFeedTwoTargets) {
  // Upstream (verified): device [a, b], targets [a, c, b], map {b -> c} gives [a, b, b].
  RetargeterGraph graph({.device_joints = {"a", "b"}, .target_joints = {"a", "c", "b"}, .joint_map = {{"b", "c"}}});
  EXPECT_THAT(graph.Run({1.0, 2.0}), ElementsAre(1.0, 2.0, 2.0));
  RetargeterGraph many_to_one(
      {.device_joints = {"a", "b"}, .target_joints = {"t"}, .joint_map = {{"b", "t"}, {"a", "t"}}});
  EXPECT_THAT(many_to_one.Run({1.0, 2.0}), ElementsAre(2.0));
}

TEST(JointStateRetargeterTest, HoldsLastOnDroppedFrameExactly) {
  RetargeterGraph graph({.device_joints = {"a", "b"}});
  graph.Run({0.9, 0.1});
  // Held values are kept in double precision: 0.1 comes back as 0.1 (upstream: 0.10000000149011612).
  const std::vector<double> held = graph.Run({});
  EXPECT_NEAR(held[0], 0.9, kExact);
  EXPECT_NEAR(held[1], 0.1, kExact);
}

TEST(JointStateRetargeterTest, ResetZerosTheHoldButLiveFramesStillMirror) {
  RetargeterGraph graph({.device_joints = {"a"}});
  EXPECT_THAT(graph.Run({}), ElementsAre(0.0));  // nothing seen yet
  graph.Run({0.5});
  EXPECT_THAT(graph.Run({}, Running(/*reset=*/true)), ElementsAre(0.0));
  graph.Run({0.5});
  EXPECT_THAT(graph.Run({0.25}, Running(/*reset=*/true)), ElementsAre(0.25));
}

TEST(JointStateRetargeterTest, ExecutionStateIsIgnored) {
  RetargeterGraph graph({.device_joints = {"a"}});
  EXPECT_THAT(graph.Run({0.3}, {GraphTime{0, 0}, false, ExecutionState::kStopped}), ElementsAre(0.3));
}

TEST(JointStateRetargeterTest, CoefficientsAreTunableParameters) {
  RetargeterGraph graph({.device_joints = {"a", "b"}, .offset = {{"b", 0.5}}});
  ParameterState& parameters = graph.parameters();
  EXPECT_EQ(std::get<double>(parameters.Get("offset.b")), 0.5);
  EXPECT_EQ(std::get<double>(parameters.Get("scale.a")), 1.0);
  EXPECT_EQ(std::get<double>(parameters.Get("sign.a")), 1.0);
  parameters.Set({{"scale.a", ParameterValue{2.0}}, {"sign.b", ParameterValue{-1.0}}});
  const std::vector<double> out = graph.Run({0.3, 0.4});
  EXPECT_NEAR(out[0], 0.6, kAffineTol);
  EXPECT_NEAR(out[1], 0.1, kAffineTol);  // 0.5 + (-1)(1)(0.4)
  EXPECT_THAT([&] { parameters.Set("sign.a", ParameterValue{-2.0}); },
              ThrowsMessage<Error>(HasSubstr("sign.a")));
  parameters.ResetToDefaults();
  EXPECT_THAT(graph.Run({0.3, 0.4}), ElementsAre(0.3, 0.9));
}

// Upstream feeds a target with no device joint a raw 0, so it outputs its offset; its own test uses that for a
// constant joint. teleopbench accepts it when the offset is explicit (the silent case stays an error, below), and the
// offset stays live-tunable.
TEST(JointStateRetargeterTest, ATargetWithAnOffsetAndNoDeviceJointIsAConstant) {
  RetargeterGraph graph({.device_joints = {"a"}, .target_joints = {"a", "fixed"}, .offset = {{"fixed", 0.25}}});
  EXPECT_THAT(graph.Run({0.7}), ElementsAre(0.7, 0.25));
  EXPECT_THAT(graph.Run({-0.3}), ElementsAre(-0.3, 0.25));
  graph.parameters().Set("offset.fixed", ParameterValue{-0.5});
  EXPECT_THAT(graph.Run({0.1}), ElementsAre(0.1, -0.5));
  const JointStateRetargeter constant("c", JointStateRetargeterMode::kJoint,
                                      {.device_joints = {"a"}, .target_joints = {"fixed"}, .offset = {{"fixed", 1.0}}});
  EXPECT_FALSE(constant.DeviceJointAffineOf("fixed").has_value());  // it follows no device joint
}

TEST(JointStateRetargeterTest, ConfigurationErrorsNameTheNodeAndJoint) {
  auto make = [](JointStateRetargeterConfig config) {
    JointStateRetargeter("leader", JointStateRetargeterMode::kJoint, std::move(config));
  };
  EXPECT_THAT([&] { make({}); }, ThrowsMessage<Error>(HasSubstr("node 'leader': device_joints is empty")));
  EXPECT_THAT([&] { make({.device_joints = {"a"}, .target_joints = {"a", "c"}}); },
              ThrowsMessage<Error>(AllOf(HasSubstr("target joint 'c' has no device joint"),
                                         HasSubstr("the device joints are [a]"),
                                         HasSubstr("give it an offset to make it a constant target"))));
  EXPECT_THAT([&] { make({.device_joints = {"a"}, .joint_map = {{"x", "a"}}}); },
              ThrowsMessage<Error>(HasSubstr("joint_map key 'x' is not a device joint")));
  EXPECT_THAT([&] { make({.device_joints = {"a"}, .joint_map = {{"a", "q"}}}); },
              ThrowsMessage<Error>(HasSubstr("joint_map maps 'a' to 'q', which is not a target joint")));
  EXPECT_THAT([&] { make({.device_joints = {"a"}, .scale = {{"b", 2.0}}}); },
              ThrowsMessage<Error>(HasSubstr("scale names 'b', which is not a target joint; the targets are [a]")));
  EXPECT_THAT([&] { make({.device_joints = {"a"}, .sign = {{"a", 3.0}}}); },
              ThrowsMessage<Error>(HasSubstr("sign of 'a' is 3; expected a value in [-1, 1]")));
  EXPECT_THAT([&] { make({.device_joints = {"a", "a"}}); },
              ThrowsMessage<Error>(HasSubstr("joint 'a' is listed twice in device_joints")));
  EXPECT_THAT([] { JointStateRetargeter("leader", JointStateRetargeterMode::kEePose, {.device_joints = {"a"}}); },
              ThrowsMessage<Error>(HasSubstr("ee_pose mode requires urdf_path and ee_link")));
  EXPECT_THAT([] { (void)ParseJointStateRetargeterMode("pose"); },
              ThrowsMessage<Error>(HasSubstr("mode must be 'joint' or 'ee_pose', got 'pose'")));
}

// The connect-time name check that upstream's docs promise (docs/source/references/retargeting/joint_space.rst) and
// its code does not perform.
TEST(JointStateRetargeterTest, SourceJointNamesMustMatchDeviceJointsAtConnect) {
  for (const std::vector<std::string>& device_joints :
       {std::vector<std::string>{"b", "a"}, std::vector<std::string>{"x", "y"}}) {
    GraphBuilder builder;
    NodeHandle source = builder.Add<JointStateSource>("source", JointStateSourceConfig{"dev", {"a", "b"}});
    NodeHandle retargeter = builder.Add<JointStateRetargeter>("retargeter", JointStateRetargeterMode::kJoint,
                                                              JointStateRetargeterConfig{.device_joints = device_joints});
    EXPECT_THAT([&] { retargeter.Connect({{"joints", source.Output("joints")}}); },
                ThrowsMessage<Error>(AllOf(HasSubstr("node 'retargeter'"), HasSubstr("input 'joints'"),
                                           HasSubstr("expected " + FormatNameList(device_joints) + ", given [a, b]"))));
  }
  GraphBuilder builder;  // a count mismatch is rejected too, as upstream
  NodeHandle source = builder.Add<JointStateSource>("source", JointStateSourceConfig{"dev", {"a", "b"}});
  NodeHandle retargeter = builder.Add<JointStateRetargeter>("retargeter", JointStateRetargeterMode::kJoint,
                                                            JointStateRetargeterConfig{.device_joints = {"a", "b", "c"}});
  EXPECT_THAT([&] { retargeter.Connect({{"joints", source.Output("joints")}}); },
              ThrowsMessage<Error>(HasSubstr("group size mismatch: expected 3 slots")));
}

TEST(JointStateRetargeterTest, So101JointPipelineActionWidthAndOrder) {
  Graph graph = BuildSo101JointPipeline();
  JointStateFrame& frame = graph.leaf_input(graph.FindLeafInput("leader", "deviceio_joint_state")).mutable_joint_state(0);
  FillFrame(frame, {{"gripper", 0.6}, {"shoulder_pan", 0.1}, {"shoulder_lift", 0.2}, {"elbow_flex", 0.3},
                    {"wrist_flex", 0.4}, {"wrist_roll", 0.5}});
  graph.Compute(Running());
  const GroupBuffer& action = graph.output("action");
  ASSERT_EQ(action.type().slot(0).shape(), (std::vector<std::int64_t>{6}));
  std::span<const float> values = action.array<float>(0);
  const std::vector<double> expected = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6};
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_NEAR(values[i], expected[i], kFloat32ActionTol);
}

// End to end: a joint the device failed to read never becomes a 0.0 command; the whole action holds.
TEST(JointStateRetargeterTest, InvalidDeviceJointHoldsTheWholeActionDownstream) {
  Graph graph = BuildSo101JointPipeline();
  const LeafInputId device = graph.FindLeafInput("leader", "deviceio_joint_state");
  std::vector<std::pair<std::string, double>> joints;
  for (std::size_t i = 0; i < kSo101Joints.size(); ++i) joints.emplace_back(kSo101Joints[i], 0.25 * double(i + 1));
  FillFrame(graph.leaf_input(device).mutable_joint_state(0), joints);
  graph.Compute(Running());
  std::vector<float> before(graph.output("action").array<float>(0).begin(), graph.output("action").array<float>(0).end());

  JointStateFrame& frame = graph.leaf_input(device).mutable_joint_state(0);
  for (JointSample& sample : frame.joints) sample.position += 1.0;
  frame.joints[2].valid = false;
  graph.Compute(Running());
  EXPECT_THAT(graph.output("action").array<float>(0), ElementsAreArray(before));
}

}  // namespace
}  // namespace tb::retarget
