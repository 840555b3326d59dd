// TensorReorderer (as upstream's, NVIDIA/IsaacTeleop@eb2cbd57:docs/source/references/retargeting/index.rst): mapping
// rules, a worked example whose result was checked against upstream's code, and teleopbench's construction-time
// rejection of labels found in no input.

#include "retarget/nodes/tensor_reorderer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"
#include "retarget/graph/graph.h"
#include "retarget/nodes/joint_state_retargeter.h"

namespace tb::retarget {
namespace {

using ::testing::AllOf;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

constexpr TensorReordererInputType kScalar = TensorReordererInputType::kScalar;
constexpr TensorReordererInputType kArray = TensorReordererInputType::kArray;

// A graph of one reorderer whose inputs are fed from outside.
class ReordererGraph {
 public:
  explicit ReordererGraph(TensorReordererConfig config) {
    GraphBuilder builder;
    NodeHandle handle = builder.Add<TensorReorderer>("tr", std::move(config));
    graph_ = std::make_unique<Graph>(std::move(builder).Build(OutputCombiner({{"action", handle.Output("output")}})));
  }
  GroupBuffer& input(std::string_view name) { return graph_->leaf_input(graph_->FindLeafInput("tr", name)); }
  std::vector<float> Run() {
    graph_->Compute({});
    std::span<const float> action = graph_->output("action").array<float>(0);
    return {action.begin(), action.end()};
  }
  Graph& graph() { return *graph_; }

 private:
  std::unique_ptr<Graph> graph_;
};

TEST(TensorReordererTest, Specs) {
  TensorReorderer reorderer("tr", {.inputs = {{"a", {"x", "y"}, kScalar}, {"b", {"p", "q", "r"}, kArray}},
                                   .output_order = {"r", "x"}});
  ASSERT_EQ(reorderer.inputs().size(), 2u);
  EXPECT_FALSE(reorderer.inputs()[0].optional);
  EXPECT_TRUE(reorderer.inputs()[0].type.has_named_slots());
  EXPECT_EQ(reorderer.inputs()[0].type.SlotNames(), (std::vector<std::string>{"x", "y"}));
  EXPECT_EQ(reorderer.inputs()[1].type.slot(0).name(), "array_input");
  EXPECT_EQ(reorderer.inputs()[1].type.slot(0).DescribeType(), "float32[3]");
  EXPECT_EQ(reorderer.outputs()[0].name, "output");
  EXPECT_EQ(reorderer.outputs()[0].type.slot(0).name(), "action_flat");
  EXPECT_EQ(reorderer.outputs()[0].type.slot(0).DescribeType(), "float32[2]");
}

// Upstream's verified example, except that its "missing" label (0.0 there) is an error here; see below.
// The action's labels are a query every node answers, so a consumer needs no cast to the reorderer's type.
TEST(TensorReordererTest, OutputElementLabelsAreTheOutputOrder) {
  const TensorReorderer reorderer("tr", {.inputs = {{"a", {"x", "y"}, kScalar}}, .output_order = {"y", "x"}});
  const Node& node = reorderer;
  EXPECT_EQ(node.OutputElementLabels(0), (std::vector<std::string>{"y", "x"}));
  EXPECT_TRUE(node.OutputElementLabels(1).empty());
  // A node whose output is not a labelled array answers with nothing.
  const JointStateRetargeter retargeter("r", JointStateRetargeterMode::kJoint, {.device_joints = {"x"}});
  EXPECT_TRUE(static_cast<const Node&>(retargeter).OutputElementLabels(0).empty());
}

TEST(TensorReordererTest, WorkedExample) {
  ReordererGraph graph({.inputs = {{"a", {"x", "y"}, kScalar}, {"b", {"p", "q", "r"}, kArray}},
                        .output_order = {"r", "x", "q", "y"}});
  graph.input("a").set_float(0, 1.0);
  graph.input("a").set_float(1, 2.0);
  std::span<float> b = graph.input("b").mutable_array<float>(0);
  b[0] = 10.0f;
  b[1] = 20.0f;
  b[2] = 30.0f;
  EXPECT_THAT(graph.Run(), ElementsAre(30.0f, 1.0f, 20.0f, 2.0f));
}

// A deviation (README): upstream fills a label named twice from the same source; here it is a configuration error.
TEST(TensorReordererTest, ALabelTwiceInOutputOrderIsRefused) {
  EXPECT_THAT([] {
    TensorReorderer("tr", {.inputs = {{"a", {"x", "y"}, kScalar}}, .output_order = {"x", "y", "x"}});
  }, ThrowsMessage<Error>(HasSubstr("node 'tr': output_order lists label 'x' twice")));
}

TEST(TensorReordererTest, FirstInputAndFirstOccurrenceWin) {
  ReordererGraph graph({.inputs = {{"first", {"k", "k2"}, kArray}, {"second", {"k"}, kScalar},
                                   {"dup", {"d", "d"}, kArray}},
                        .output_order = {"k", "d"}});
  std::span<float> first = graph.input("first").mutable_array<float>(0);
  first[0] = 1.0f;
  first[1] = 2.0f;
  graph.input("second").set_float(0, 5.0);
  std::span<float> dup = graph.input("dup").mutable_array<float>(0);
  dup[0] = 7.0f;
  dup[1] = 8.0f;
  EXPECT_THAT(graph.Run(), ElementsAre(1.0f, 7.0f));
}

TEST(TensorReordererTest, EmptyOrderGivesAnEmptyAction) {
  ReordererGraph graph({.inputs = {{"a", {"x"}, kScalar}}, .output_order = {}});
  graph.input("a").set_float(0, 1.0);
  EXPECT_TRUE(graph.Run().empty());
}

TEST(TensorReordererTest, LabelInNoInputIsAConstructionError) {
  EXPECT_THAT(
      [] {
        TensorReorderer("tr", {.inputs = {{"a", {"x", "y"}, kScalar}}, .output_order = {"x", "missing"}});
      },
      ThrowsMessage<Error>(AllOf(HasSubstr("node 'tr': output_order label 'missing' is in no input"),
                                 HasSubstr("the input elements are [x, y]"))));
}

TEST(TensorReordererTest, OtherConfigurationErrors) {
  EXPECT_THAT([] { TensorReorderer("tr", {.inputs = {{"a", {"x"}, kScalar}, {"a", {"y"}, kScalar}}}); },
              ThrowsMessage<Error>(HasSubstr("input 'a' is configured twice")));
  EXPECT_THAT([] { TensorReorderer("tr", {.inputs = {{"a", {"x", "x"}, kScalar}}}); },
              ThrowsMessage<Error>(HasSubstr("scalar input 'a' lists element 'x' twice")));
  EXPECT_THAT([] { (void)ParseTensorReordererInputType("vector"); },
              ThrowsMessage<Error>(HasSubstr("input type must be 'scalar' or 'array', got 'vector'")));
}

TEST(TensorReordererTest, ScalarLabelsAreCheckedAgainstTheUpstreamJointNames) {
  GraphBuilder builder;
  NodeHandle retargeter = builder.Add<JointStateRetargeter>("joints", JointStateRetargeterMode::kJoint,
                                                            JointStateRetargeterConfig{.device_joints = {"a", "b"}});
  NodeHandle reorderer = builder.Add<TensorReorderer>(
      "tr", TensorReordererConfig{.inputs = {{"joint_targets", {"b", "a"}, kScalar}}, .output_order = {"a", "b"}});
  EXPECT_THAT([&] { reorderer.Connect({{"joint_targets", retargeter.Output("joint_targets")}}); },
              ThrowsMessage<Error>(HasSubstr("names differ: expected [b, a], given [a, b]")));
}

TEST(TensorReordererTest, ArrayInputRejectsAWrongShapeAtConnect) {
  class Pose final : public Node {
   public:
    explicit Pose(std::string name) : Node(std::move(name)) {
      AddOutput("ee_pose", GroupType("ee_pose", {SlotType::Array("pose", DType::kFloat32, {7})}), false);
    }
    std::string_view kind() const override { return "Pose"; }
    void Compute(const NodeInputs&, NodeOutputs& outputs, const ComputeContext&) override { outputs[0].set_present(); }
  };
  GraphBuilder builder;
  NodeHandle pose = builder.Add<Pose>("pose");
  NodeHandle six = builder.Add<TensorReorderer>(
      "six", TensorReordererConfig{.inputs = {{"ee_pose", {"a", "b", "c", "d", "e", "f"}, kArray}},
                                   .output_order = {"a"}});
  EXPECT_THAT([&] { six.Connect({{"ee_pose", pose.Output("ee_pose")}}); },
              ThrowsMessage<Error>(HasSubstr("expected float32[6] 'array_input', given float32[7] 'pose'")));
  // The names differ ("pose" vs "array_input") but only the structure counts for arrays, as upstream.
  NodeHandle seven = builder.Add<TensorReorderer>(
      "seven", TensorReordererConfig{.inputs = {{"ee_pose", {"x", "y", "z", "qx", "qy", "qz", "qw"}, kArray}},
                                     .output_order = {"qw"}});
  seven.Connect({{"ee_pose", pose.Output("ee_pose")}});
}

}  // namespace
}  // namespace tb::retarget
