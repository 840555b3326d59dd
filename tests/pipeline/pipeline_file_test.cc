#include "retarget/pipeline/pipeline_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "retarget/core/error.h"
#include "retarget/graph/standard_groups.h"
#include "retarget/nodes/value_input.h"
#include "retarget/pipeline/node_registry.h"

namespace tb::pipeline {
namespace {

using retarget::ComputeContext;
using retarget::Graph;
using testing::AllOf;
using testing::HasSubstr;
using testing::ThrowsMessage;

constexpr double kExactTol = 0.0;       // values that pass through float64 arithmetic unchanged
constexpr double kFloat32Tol = 1e-7;   // values that went through a float32 action

std::filesystem::path WriteTempFile(const std::string& name, const std::string& text) {
  const std::filesystem::path path = std::filesystem::path(testing::TempDir()) / name;
  std::ofstream(path) << text;
  return path;
}

// Builds `text` as pipe.yaml and expects a tb::Error whose message contains `expected`.
void ExpectPipelineError(const std::string& text, const std::string& expected) {
  EXPECT_THAT([&] { ParsePipeline(text, "pipe.yaml"); }, ThrowsMessage<Error>(HasSubstr(expected))) << text;
}

// Every built-in kind, with every JointStateRetargeter joint-mode key and both TensorReorderer input types.
constexpr const char* kAllKinds = R"(nodes:
  - id: src
    kind: JointStateSource
    config: {collection_id: dev, joint_names: [a, b]}
  - id: retarget
    kind: JointStateRetargeter
    config:
      mode: joint
      device_joints: [a, b]
      target_joints: [x, y]
      joint_map: {a: x, b: y}
      scale: {x: 2.0}
      offset: {y: 1}
      sign: {y: -1}
    inputs: {joints: [src, joints]}
  - id: extra
    kind: ValueInput
    config: {joints: [p, q]}
  - id: anchor
    kind: ValueInput
    config: {type: TransformMatrix, optional: true}
  - id: reorder
    kind: TensorReorderer
    config:
      inputs:
        - {name: targets, type: scalar, elements: [x, y]}
        - {name: extras, elements: [p, q]}
      output_order: [y, p, x, q]
    inputs:
      targets: [retarget, joint_targets]
      extras: [extra, value]
  - id: flat
    kind: TensorReorderer
    config:
      inputs: [{name: arr, type: array, elements: [u, v]}]
      output_order: [v, u]
outputs:
  action: [reorder, output]
  anchor: [anchor, value]
  flat: [flat, output]
)";

TEST(PipelineFileTest, BuildsEveryBuiltInKind) {
  Graph graph = ParsePipeline(kAllKinds, "all.yaml");
  ASSERT_EQ(graph.num_outputs(), 3u);

  JointStateFrame& frame = graph.leaf_input(graph.FindLeafInput("src", "deviceio_joint_state")).mutable_joint_state(0);
  frame.device_id = "dev";
  frame.joints = {JointSample{.name = "a", .position = 0.5}, JointSample{.name = "b", .position = 0.25}};
  retarget::GroupBuffer& extra = graph.leaf_input(graph.FindLeafInput("extra", "value"));
  extra.set_float(0, 3.0);
  extra.set_float(1, 4.0);
  retarget::GroupBuffer& flat = graph.leaf_input(graph.FindLeafInput("flat", "arr"));
  flat.mutable_array<float>(0)[0] = 10.0f;
  flat.mutable_array<float>(0)[1] = 20.0f;
  graph.Compute(ComputeContext{});

  // x = 2 a = 1; y = 1 - b = 0.75; the order is [y, p, x, q].
  std::span<const float> action = graph.output("action").array<float>(0);
  ASSERT_EQ(action.size(), 4u);
  EXPECT_NEAR(action[0], 0.75, kFloat32Tol);
  EXPECT_NEAR(action[1], 3.0, kFloat32Tol);
  EXPECT_NEAR(action[2], 1.0, kFloat32Tol);
  EXPECT_NEAR(action[3], 4.0, kFloat32Tol);
  EXPECT_FALSE(graph.output("anchor").present());  // optional and not fed
  EXPECT_EQ(graph.output("anchor").type().slot(0).DescribeType(), "float32[4,4]");
  std::span<const float> swapped = graph.output("flat").array<float>(0);
  EXPECT_NEAR(swapped[0], 20.0, kExactTol);
  EXPECT_NEAR(swapped[1], 10.0, kExactTol);
}

TEST(PipelineFileTest, LoadsTheExamplePipeline) {
  Graph graph = LoadPipelineFile(TB_SOURCE_DIR "/scenes/pipelines/so101_joint_mirror.yaml");
  ASSERT_EQ(graph.num_outputs(), 1u);
  EXPECT_EQ(graph.output_name(retarget::GraphOutputId{0}), "action");
  ASSERT_EQ(graph.leaf_inputs().size(), 1u);
  EXPECT_EQ(graph.leaf_inputs()[0].node, "leader");
  EXPECT_EQ(graph.leaf_inputs()[0].input, "deviceio_joint_state");
  EXPECT_EQ(graph.output("action").type().slot(0).DescribeType(), "float32[6]");
}

TEST(PipelineFileTest, LoadsAJsonFileWithNodesInAnyOrder) {
  // The consumer comes before its source, and the file is JSON (read as YAML).
  const std::filesystem::path path = WriteTempFile("mirror.json", R"({
  "nodes": [
    {"id": "joints", "kind": "JointStateRetargeter",
     "config": {"mode": "joint", "device_joints": ["a"], "scale": {"a": -2}},
     "inputs": {"joints": ["src", "joints"]}},
    {"id": "src", "kind": "JointStateSource", "config": {"collection_id": "dev", "joint_names": ["a"]}}
  ],
  "outputs": {"targets": ["joints", "joint_targets"]}
})");
  Graph graph = LoadPipelineFile(path);
  JointStateFrame& frame = graph.leaf_input(graph.FindLeafInput("src", "deviceio_joint_state")).mutable_joint_state(0);
  frame.joints = {JointSample{.name = "a", .position = 0.125}};
  graph.Compute(ComputeContext{});
  EXPECT_NEAR(graph.output("targets").float_at(0), -0.25, kExactTol);
}

TEST(PipelineFileTest, JsonErrorsHaveLinesToo) {
  const std::filesystem::path path = WriteTempFile("bad.json", R"({
  "nodes": [
    {"id": "src", "kind": "JointStateSource",
     "config": {"collection_id": "dev", "joint_names": "a"}}
  ],
  "outputs": {"out": ["src", "joints"]}
})");
  EXPECT_THAT([&] { LoadPipelineFile(path); },
              ThrowsMessage<Error>(HasSubstr(path.string() + ":4: node 'src': config key 'joint_names': expected a "
                                                              "list of strings, got the quoted string 'a'")));
}

TEST(PipelineFileTest, MissingFile) {
  EXPECT_THAT([] { LoadPipelineFile("no/such/p.yaml"); },
              ThrowsMessage<Error>(HasSubstr("LoadPipelineFile(): cannot read pipeline 'no/such/p.yaml': no such file")));
}

TEST(PipelineFileTest, RefusesWhatIsNotARegularFile) {
  EXPECT_THAT([] { LoadPipelineFile("/dev/zero"); },  // a reader of it would never end
              ThrowsMessage<Error>(HasSubstr("cannot read pipeline '/dev/zero': not a regular file")));
}

TEST(PipelineFileTest, MoreThanOneDocumentIsRefusedAndNeverHangs) {
  ExpectPipelineError("nodes: []\n---\noutputs: {}\n", "pipe.yaml:2: expected one YAML document, found more");
  // yaml-cpp 0.7's LoadAll never returns on these (jbeder/yaml-cpp#1040); found by tests/fuzz/pipeline_file_fuzz.
  ExpectPipelineError(",", "pipe.yaml:1: expected one YAML document, found more");
  ExpectPipelineError("- a\n,", "pipe.yaml:");
  ExpectPipelineError("---\n,", "pipe.yaml:");
}

TEST(PipelineFileTest, YamlSyntaxErrorHasItsLine) {
  ExpectPipelineError("nodes:\n  - id: a\n    kind: [JointStateSource\noutputs: {}\n",
                      "pipe.yaml:4: YAML syntax error");
}

TEST(PipelineFileTest, EmptyAndMalformedDocuments) {
  ExpectPipelineError("", "pipe.yaml:1: the pipeline is empty; expected a mapping with keys [nodes, outputs]");
  ExpectPipelineError("- a\n- b\n", "pipe.yaml:1: expected a mapping with keys [nodes, outputs], got a list");
  ExpectPipelineError("nodes: []\noutputs: {a: [b, c]}\n",
                      "pipe.yaml:1: key 'nodes': expected a non-empty list of nodes, got an empty list");
  ExpectPipelineError("nodes:\n  - id: a\n    kind: ValueInput\n    config: {joints: [j]}\n",
                      "pipe.yaml:1: key 'outputs' is missing");
  ExpectPipelineError(
      "nodes:\n  - id: a\n    kind: ValueInput\n    config: {joints: [j]}\noutputs: {v: [a, value]}\n"
      "extra: 1\n",
      "pipe.yaml:6: key 'extra' is unknown; expected one of [nodes, outputs]");
  ExpectPipelineError("nodes:\n  - a\noutputs: {a: [b, c]}\n",
                      "pipe.yaml:2: nodes[0]: expected a mapping with keys [id, kind, config, "
                      "inputs], got 'a'");
  ExpectPipelineError("nodes:\n  - id: a\n    kind: ValueInput\n    config: {joints: [j]}\noutputs: {}\n",
                      "pipe.yaml:5: key 'outputs': expected a non-empty mapping");
}

constexpr const char* kSourceHeader = R"(nodes:
  - id: leader
    kind: JointStateSource
)";

TEST(PipelineFileTest, UnknownConfigKeyListsTheExpectedKeys) {
  ExpectPipelineError(std::string(kSourceHeader) + R"(    config:
      collection_id: so101_leader
      joint_name: [a, b]
outputs: {j: [leader, joints]}
)",
                      "pipe.yaml:6: node 'leader': config key 'joint_name' is unknown; expected one of "
                      "[collection_id, joint_names]");
}

TEST(PipelineFileTest, MissingConfigKey) {
  ExpectPipelineError(std::string(kSourceHeader) + R"(    config:
      collection_id: so101_leader
outputs: {j: [leader, joints]}
)",
                      "pipe.yaml:5: node 'leader': config key 'joint_names' is missing; expected a list of strings");
  // No config at all: the node's line.
  ExpectPipelineError(std::string(kSourceHeader) + "outputs: {j: [leader, joints]}\n",
                      "pipe.yaml:2: node 'leader': config key 'collection_id' is missing; expected a string");
}

TEST(PipelineFileTest, WrongValueTypes) {
  ExpectPipelineError(std::string(kSourceHeader) + R"(    config:
      collection_id: so101_leader
      joint_names: {a: 1}
outputs: {j: [leader, joints]}
)",
                      "pipe.yaml:6: node 'leader': config key 'joint_names': expected a list of strings, got a "
                      "mapping");
  ExpectPipelineError(std::string(kSourceHeader) + R"(    config:
      collection_id: so101_leader
      joint_names:
        - a
        - [b]
outputs: {j: [leader, joints]}
)",
                      "pipe.yaml:8: node 'leader': config key 'joint_names' element 1: expected a string, got a list");
  ExpectPipelineError(std::string(kSourceHeader) + R"(    config: [collection_id]
outputs: {j: [leader, joints]}
)",
                      "pipe.yaml:4: node 'leader': key 'config': expected a mapping, got a list");
}

constexpr const char* kRetargeterHeader = R"(nodes:
  - id: r
    kind: JointStateRetargeter
    config:
)";

TEST(PipelineFileTest, NumbersBoolsAndMaps) {
  const std::string outputs = "outputs: {t: [r, joint_targets]}\n";
  ExpectPipelineError(std::string(kRetargeterHeader) + "      mode: joint\n      device_joints: [a]\n"
                          "      scale: {a: \"2\"}\n" + outputs,
                      "pipe.yaml:7: node 'r': config key 'scale' key 'a': expected a finite number, got the quoted "
                      "string '2'");
  ExpectPipelineError(std::string(kRetargeterHeader) + "      mode: joint\n      device_joints: [a]\n"
                          "      offset: {a: .inf}\n" + outputs,
                      "pipe.yaml:7: node 'r': config key 'offset' key 'a': expected a finite number, got '.inf'");
  ExpectPipelineError(std::string(kRetargeterHeader) + "      mode: joint\n      device_joints: [a]\n"
                          "      clutch: maybe\n" + outputs,
                      "pipe.yaml:7: node 'r': config key 'clutch': expected true or false, got 'maybe'");
  ExpectPipelineError(std::string(kRetargeterHeader) + "      mode: joint\n      device_joints: [a]\n"
                          "      joint_map: {a: a, a: b}\n" + outputs,
                      "pipe.yaml:7: node 'r': config key 'joint_map': key 'a' is given twice (first at line 7)");
  ExpectPipelineError(std::string(kRetargeterHeader) + "      mode: mirror\n      device_joints: [a]\n" + outputs,
                      "pipe.yaml:5: node 'r': config key 'mode': expected one of [joint, ee_pose], got 'mirror'");
  ExpectPipelineError(std::string(kRetargeterHeader) + "      mode: joint\n      mode: joint\n" + outputs,
                      "pipe.yaml:6: node 'r': config key 'mode' is given twice (first at line 5)");
  ExpectPipelineError(std::string(kRetargeterHeader) + "      mode:\n      device_joints: [a]\n" + outputs,
                      "pipe.yaml:5: node 'r': config key 'mode' has no value; expected one of [joint, ee_pose]");
}

TEST(PipelineFileTest, EePoseModeReachesTheConstructor) {
  ExpectPipelineError(std::string(kRetargeterHeader) + R"(      mode: ee_pose
      device_joints: [a]
      urdf_path: robot.urdf
      ee_link: tool
      gripper_joint: a
      gripper_open: 0
      gripper_close: 1.5
      clutch: true
outputs: {t: [r, joint_targets]}
)",
                      "pipe.yaml:2: node 'r': ");
}

TEST(PipelineFileTest, ConstructorErrorsGetTheNodeLine) {
  ExpectPipelineError(R"(nodes:
  - id: v
    kind: ValueInput
    config: {joints: [a]}
  - id: order
    kind: TensorReorderer
    config:
      inputs: [{name: j, elements: [a]}]
      output_order: [a, b]
    inputs: {j: [v, value]}
outputs: {action: [order, output]}
)",
                      "pipe.yaml:5: node 'order': TensorReorderer(): node 'order': output_order label 'b' is in no "
                      "input");
  ExpectPipelineError(std::string(kSourceHeader) + R"(    config: {collection_id: d, joint_names: [a, a]}
outputs: {j: [leader, joints]}
)",
                      "pipe.yaml:2: node 'leader': JointStateSource(): node 'leader': joint 'a' is listed twice");
}

TEST(PipelineFileTest, NestedObjectKeys) {
  ExpectPipelineError(R"(nodes:
  - id: order
    kind: TensorReorderer
    config:
      inputs:
        - {name: j, type: scalar, elements: [a]}
        - name: k
          elemnts: [b]
      output_order: [a]
outputs: {action: [order, output]}
)",
                      "pipe.yaml:8: node 'order': config key 'inputs[1].elemnts' is unknown; expected one of [name, "
                      "type, elements]");
  ExpectPipelineError(R"(nodes:
  - id: order
    kind: TensorReorderer
    config:
      inputs: [{name: j, type: vector, elements: [a]}]
      output_order: [a]
outputs: {action: [order, output]}
)",
                      "pipe.yaml:5: node 'order': config key 'inputs[0].type': expected one of [scalar, array], got "
                      "'vector'");
}

TEST(PipelineFileTest, ValueInputConfigs) {
  ExpectPipelineError(
      "nodes:\n  - id: v\n    kind: ValueInput\n    config: {type: Transform}\n"
      "outputs: {v: [v, value]}\n",
      "pipe.yaml:4: node 'v': config key 'type': unknown group 'Transform'; expected one of "
      "[HandInput, HeadInput, ControllerInput, FullBodyInput, TransformMatrix, Generic3AxisPedalInput]");
  ExpectPipelineError("nodes:\n  - id: v\n    kind: ValueInput\n    config: {type: HandInput, joints: [a]}\n"
                      "outputs: {v: [v, value]}\n",
                      "pipe.yaml:4: node 'v': give either config key 'type'");
  ExpectPipelineError("nodes:\n  - id: v\n    kind: ValueInput\n    config: {optional: true}\n"
                      "outputs: {v: [v, value]}\n",
                      "pipe.yaml:4: node 'v': config key 'type' (a standard group) or 'joints' (a list of names) is "
                      "missing");
  Graph graph = ParsePipeline("nodes:\n  - {id: hand, kind: ValueInput, config: {type: HandInput, optional: true}}\n"
                              "outputs: {hand: [hand, value]}\n",
                              "pipe.yaml");
  EXPECT_EQ(graph.output("hand").type().size(), 4u);
  EXPECT_TRUE(graph.leaf_inputs()[0].spec->optional);
}

TEST(PipelineFileTest, UnknownKind) {
  ExpectPipelineError("nodes:\n  - id: x\n    kind: Foo\noutputs: {a: [x, y]}\n",
                      "pipe.yaml:3: node 'x': unknown kind 'Foo'; the kinds are [ControllerTransform, "
                      "ControllersSource, DexBiManualRetargeter, DexHandRetargeter, EePoseRateLimiter, ");
}

TEST(PipelineFileTest, NodeEntryErrors) {
  ExpectPipelineError("nodes:\n  - kind: ValueInput\noutputs: {a: [x, y]}\n",
                      "pipe.yaml:2: key 'id' is missing; expected a string");
  ExpectPipelineError("nodes:\n  - id: x\n    kind: ValueInput\n    config: {joints: [a]}\n    input: {}\n"
                      "outputs: {a: [x, value]}\n",
                      "pipe.yaml:5: node 'x': key 'input' is unknown; expected one of [id, kind, config, inputs]");
  ExpectPipelineError("nodes:\n  - id: x\n    kind: ValueInput\n    config: {joints: [a]}\n"
                      "  - id: x\n    kind: ValueInput\n    config: {joints: [b]}\noutputs: {a: [x, value]}\n",
                      "pipe.yaml:5: node 'x': the id is used twice (first at line 2)");
  ExpectPipelineError("nodes:\n  - id: ''\n    kind: ValueInput\noutputs: {a: [x, value]}\n",
                      "pipe.yaml:2: key 'id': the node id is empty");
}

constexpr const char* kMirror = R"(nodes:
  - id: leader
    kind: JointStateSource
    config: {collection_id: so101_leader, joint_names: [a, b]}
  - id: leader_joints
    kind: JointStateRetargeter
    config: {mode: joint, device_joints: [a, b]}
    inputs:
      joints: [%SOURCE%, %OUTPUT%]
  - id: action_reorderer
    kind: TensorReorderer
    config:
      inputs: [{name: joint_targets, elements: [a, b]}]
      output_order: [a, b]
    inputs: {joint_targets: [leader_joints, joint_targets]}
outputs:
  action: [action_reorderer, output]
)";

std::string Mirror(const std::string& source, const std::string& output) {
  std::string text = kMirror;
  text.replace(text.find("%SOURCE%"), 8, source);
  text.replace(text.find("%OUTPUT%"), 8, output);
  return text;
}

TEST(PipelineFileTest, ConnectionErrors) {
  EXPECT_NO_THROW(ParsePipeline(Mirror("leader", "joints"), "pipe.yaml"));
  ExpectPipelineError(Mirror("leadr", "joints"),
                      "pipe.yaml:9: node 'leader_joints': input 'joints': unknown node 'leadr'; the nodes are "
                      "[leader, leader_joints, action_reorderer]");
  ExpectPipelineError(Mirror("leader", "joint"),
                      "pipe.yaml:9: node 'leader_joints': input 'joints': node 'leader' (JointStateSource) has no "
                      "output 'joint'; its outputs are [joints]");
  std::string wrong_input = Mirror("leader", "joints");
  wrong_input.replace(wrong_input.find("joints: [leader"), 6, "jonts");
  ExpectPipelineError(wrong_input, "pipe.yaml:9: node 'leader_joints': input 'jonts' is unknown; the inputs of "
                                   "JointStateRetargeter 'leader_joints' are [joints]");
  std::string bad_selector = kMirror;
  bad_selector.replace(bad_selector.find("[%SOURCE%, %OUTPUT%]"), 20, "leader.joints");
  ExpectPipelineError(bad_selector, "pipe.yaml:9: node 'leader_joints': input 'joints': expected [node id, output "
                                    "name], got 'leader.joints'");
  // GraphBuilder::Connect's own check: an optional output into a required input.
  std::string optional_into_required = Mirror("leader", "joints");
  optional_into_required.replace(optional_into_required.find("[leader_joints, joint_targets]"), 30,
                                 "[leader, joints]");
  ExpectPipelineError(optional_into_required,
                      "pipe.yaml:10: node 'action_reorderer': GraphBuilder::Connect(): node 'action_reorderer' "
                      "(TensorReorderer): input 'joint_targets' cannot take output 'joints' of node 'leader'");
}

TEST(PipelineFileTest, JointNameMismatchIsRejectedWithBothLists) {
  std::string text = Mirror("leader", "joints");
  text.replace(text.find("device_joints: [a, b]"), 21, "device_joints: [b, a]");
  text.replace(text.find("elements: [a, b]"), 16, "elements: [b, a]");
  text.replace(text.find("output_order: [a, b]"), 20, "output_order: [b, a]");
  EXPECT_THAT([&] { ParsePipeline(text, "pipe.yaml"); },
              ThrowsMessage<Error>(AllOf(HasSubstr("pipe.yaml:5: node 'leader_joints': "), HasSubstr("[b, a]"),
                                         HasSubstr("[a, b]"))));
}

TEST(PipelineFileTest, OutputErrors) {
  std::string unknown = Mirror("leader", "joints");
  unknown.replace(unknown.find("action: [action_reorderer, output]"), 34, "action: [reorderer, output]");
  ExpectPipelineError(unknown, "pipe.yaml:17: output 'action': unknown node 'reorderer'; the nodes are");
  std::string unused = Mirror("leader", "joints");
  unused.replace(unused.find("outputs:"), 8, "  - {id: spare, kind: ValueInput, config: {joints: [s]}}\noutputs:");
  ExpectPipelineError(unused, "pipe.yaml:16: node 'spare': does not feed any graph output");
}

TEST(PipelineFileTest, CycleIsReportedAtOutputs) {
  ExpectPipelineError(R"(nodes:
  - id: a
    kind: JointStateRetargeter
    config: {mode: joint, device_joints: [j]}
    inputs: {joints: [b, joint_targets]}
  - id: b
    kind: JointStateRetargeter
    config: {mode: joint, device_joints: [j]}
    inputs: {joints: [a, joint_targets]}
outputs:
  t: [a, joint_targets]
)",
                      "pipe.yaml:10: GraphBuilder::Build(): the graph has a cycle");
}

// A custom kind, registered in a registry of its own: an adder of two named joints.
class SumNode final : public retarget::Node {
 public:
  SumNode(std::string name, double gain) : Node(std::move(name)), gain_(gain) {
    AddInput("in", retarget::GroupType::NamedScalars("in", {"p", "q"}), /*optional=*/false);
    AddOutput("sum", retarget::GroupType("sum", {retarget::SlotType::Float("value")}), /*optional=*/false);
  }
  std::string_view kind() const override { return "Sum"; }
  void Compute(const retarget::NodeInputs& inputs, retarget::NodeOutputs& outputs,
               const ComputeContext& /*context*/) override {
    outputs[0].set_float(0, gain_ * (inputs[0].float_at(0) + inputs[0].float_at(1)));
  }

 private:
  double gain_;
};

TEST(NodeRegistryTest, CustomKind) {
  NodeRegistry registry;
  RegisterBuiltInKinds(registry);
  registry.Register("Sum", [](const std::string& id, ConfigReader& config) {
    config.ExpectKeys({"gain"});
    return std::make_unique<SumNode>(id, config.GetOptionalDouble("gain").value_or(1.0));
  });
  EXPECT_THAT([&] { registry.Register("Sum", [](const std::string&, ConfigReader&) { return nullptr; }); },
              ThrowsMessage<Error>(HasSubstr("kind 'Sum' is already registered")));

  Graph graph = ParsePipeline(R"(nodes:
  - {id: s, kind: Sum, config: {gain: 0.5}, inputs: {in: [v, value]}}
  - {id: v, kind: ValueInput, config: {joints: [p, q]}}
outputs: {sum: [s, sum]}
)",
                              "custom.yaml", registry);
  retarget::GroupBuffer& in = graph.leaf_input(graph.FindLeafInput("v", "value"));
  in.set_float(0, 3.0);
  in.set_float(1, 5.0);
  graph.Compute(ComputeContext{});
  EXPECT_NEAR(graph.output("sum").float_at(0), 4.0, kExactTol);

  // The global registry does not know it.
  EXPECT_THAT([] { ParsePipeline("nodes:\n  - {id: s, kind: Sum}\noutputs: {sum: [s, sum]}\n", "pipe.yaml"); },
              ThrowsMessage<Error>(HasSubstr("pipe.yaml:2: node 's': unknown kind 'Sum'")));
}

TEST(NodeRegistryTest, KeysAFactoryDoesNotReadAreRejectedAfterIt) {
  NodeRegistry registry;
  RegisterBuiltInKinds(registry);
  // No ExpectKeys: the loader's final check still catches the typo, listing the keys the factory read.
  registry.Register("Sum", [](const std::string& id, ConfigReader& config) {
    return std::make_unique<SumNode>(id, config.GetOptionalDouble("gain").value_or(1.0));
  });
  EXPECT_THAT(
      [&] {
        ParsePipeline("nodes:\n  - id: s\n    kind: Sum\n    config:\n      gian: 2\n"
                      "    inputs: {in: [v, value]}\n  - {id: v, kind: ValueInput, config: {joints: [p, q]}}\n"
                      "outputs: {sum: [s, sum]}\n",
                      "custom.yaml", registry);
      },
      ThrowsMessage<Error>(HasSubstr("custom.yaml:5: node 's': config key 'gian' is unknown; expected one of [gain]")));
}

TEST(NodeRegistryTest, FactoryMustUseTheId) {
  NodeRegistry registry;
  registry.Register("Sum", [](const std::string&, ConfigReader&) { return std::make_unique<SumNode>("other", 1.0); });
  EXPECT_THAT([&] { ParsePipeline("nodes:\n  - {id: s, kind: Sum}\noutputs: {sum: [s, sum]}\n", "p.yaml", registry); },
              ThrowsMessage<Error>(HasSubstr("p.yaml:2: node 's': the factory of kind 'Sum' made a node named "
                                             "'other'")));
  EXPECT_THAT([&] { registry.Register("", nullptr); }, ThrowsMessage<Error>(HasSubstr("the kind is empty")));
}

TEST(NodeRegistryTest, GlobalHasTheBuiltInKinds) {
  EXPECT_THAT(NodeRegistry::Global().Kinds(),
              testing::ElementsAre("ControllerTransform", "ControllersSource", "DexBiManualRetargeter",
                                   "DexHandRetargeter", "EePoseRateLimiter",
                                   "FootPedalRootCmdRetargeter", "FullBodySource", "Generic3AxisPedalSource",
                                   "GripperRetargeter", "HandTransform", "HandsSource", "HeadSource", "HeadTransform",
                                   "JointLeadCompensator", "JointRateLimiter", "JointStateRetargeter",
                                   "JointStateSource", "LocomotionFixedRootCmdRetargeter",
                                   "LocomotionRootCmdRetargeter", "SO101ClutchRetargeter", "SO101GripperRetargeter",
                                   "Se3AbsRetargeter", "Se3RelRetargeter", "TensorReorderer",
                                   "TriHandBiManualMotionControllerRetargeter", "TriHandMotionControllerRetargeter",
                                   "ValueInput"));
  EXPECT_NE(NodeRegistry::Global().Find("ValueInput"), nullptr);
  EXPECT_EQ(NodeRegistry::Global().Find("Nope"), nullptr);
}

TEST(PipelineFileTest, MessagesAreOneLine) {
  try {
    ParsePipeline(Mirror("leadr", "joints"), "pipe.yaml");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tb::pipeline

namespace tb::pipeline {
namespace {

// ee_pose mode and both rate limiters from a file; the URDF path is resolved next to the pipeline file.
TEST(PipelineFileTest, EePoseAndRateLimitersFromAFile) {
  retarget::Graph graph = LoadPipelineFile(std::string(TB_TEST_DATA_DIR) + "/mini_2dof_ee_pose.yaml");
  JointStateFrame& frame =
      graph.leaf_input(graph.FindLeafInput("leader", "deviceio_joint_state")).mutable_joint_state(0);
  frame.joints.resize(3);
  frame.joints[0].name = "j1";
  frame.joints[1].name = "j2";
  frame.joints[2].name = "gripper";
  frame.joints[2].position = 1.0;
  graph.Compute({retarget::GraphTime{0, 0}, false, retarget::ExecutionState::kRunning});
  // The first frame passes the limiter unclamped: the tool at q = 0 is (0.2, 0, 0.1).
  std::span<const float> pose = graph.output("ee_pose").array<float>(0);
  EXPECT_NEAR(pose[0], 0.2, 1e-6);
  EXPECT_NEAR(pose[2], 0.1, 1e-6);
  EXPECT_DOUBLE_EQ(graph.output("gripper").float_at(0), 0.5);
  EXPECT_TRUE(graph.output("joints").present());
}

TEST(PipelineFileTest, RateLimiterConfigErrorsNameTheNode) {
  ExpectPipelineError(R"(nodes:
  - id: harness
    kind: JointRateLimiter
    config: {joint_names: [a], max_consecutive_rejections: 2.5}
outputs: {j: [harness, joint_targets]}
)",
                      "pipe.yaml:2: node 'harness': config key 'max_consecutive_rejections': expected a whole "
                      "number >= 0 (0: refuse for ever), got 2.5");
  ExpectPipelineError(R"(nodes:
  - id: harness
    kind: EePoseRateLimiter
    config: {max_joint_velocity: 1.0}
outputs: {p: [harness, ee_pose]}
)",
                      "config key 'max_joint_velocity' is unknown");
}

}  // namespace
}  // namespace tb::pipeline
