#include "retarget/pipeline/frames_jsonl.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <memory>
#include <string>

#include "retarget/core/error.h"
#include "retarget/nodes/value_input.h"
#include "retarget/pipeline/node_registry.h"
#include "retarget/pipeline/pipeline_file.h"

namespace tb::pipeline {
namespace {

using retarget::ComputeContext;
using retarget::DType;
using retarget::ExecutionState;
using retarget::Graph;
using retarget::GroupType;
using retarget::SlotType;
using testing::HasSubstr;
using testing::ThrowsMessage;

constexpr const char* kExamplePipeline = TB_SOURCE_DIR "/scenes/pipelines/so101_joint_mirror.yaml";

// A leader frame for the example pipeline with the six SO-101 joints at `positions` (JSON number texts).
std::string LeaderLine(std::int64_t t_ns, const std::vector<std::string>& positions, const std::string& extra = "") {
  static const std::vector<std::string> kJoints = {"shoulder_pan", "shoulder_lift", "elbow_flex",
                                                   "wrist_flex",   "wrist_roll",    "gripper"};
  std::string joints;
  for (std::size_t i = 0; i < kJoints.size(); ++i) {
    if (i > 0) joints += ", ";
    joints += R"({"name": ")" + kJoints[i] + R"(", "position": )" + positions[i] + "}";
  }
  return R"({"t_ns": )" + std::to_string(t_ns) + extra +
         R"(, "inputs": {"leader": {"deviceio_joint_state": {"device_id": "so101_leader", "joints": [)" + joints +
         "]}}}}";
}

// Reads, computes and writes one frame; returns the output line.
class Runner {
 public:
  explicit Runner(Graph graph) : graph_(std::move(graph)), reader_(graph_, "frames.jsonl"), writer_(graph_) {}
  // The reader and writer point at graph_.
  Runner(Runner&&) = delete;

  std::string Run(const std::string& line) {
    context_ = reader_.ReadLine(line, ++line_number_);
    graph_.Compute(context_);
    std::string out;
    writer_.AppendLine(context_.graph_time.sim_time_ns, out);
    return out;
  }
  // Only parses (for error tests); `line_number` is what the message must show.
  void Read(const std::string& line, std::size_t line_number) { context_ = reader_.ReadLine(line, line_number); }

  const ComputeContext& context() const { return context_; }
  Graph& graph() { return graph_; }

 private:
  Graph graph_;
  FrameReader reader_;
  FrameWriter writer_;
  ComputeContext context_;
  std::size_t line_number_ = 0;
};

Runner ExampleRunner() { return Runner(LoadPipelineFile(kExamplePipeline)); }

constexpr const char* kSixTenths = R"({"t_ns":5,"outputs":{"action":{"action_flat":[0.1,0.2,0.3,0.4,0.5,0.6]}}})"
                                   "\n";

TEST(FramesJsonlTest, PositionsBecomeTheAction) {
  Runner runner = ExampleRunner();
  EXPECT_EQ(runner.Run(LeaderLine(5, {"0.1", "0.2", "0.3", "0.4", "0.5", "0.6"})), kSixTenths);
  EXPECT_EQ(runner.context().graph_time.sim_time_ns, 5);
  EXPECT_EQ(runner.context().graph_time.real_time_ns, 5);
  EXPECT_FALSE(runner.context().reset);
  EXPECT_EQ(runner.context().execution_state, ExecutionState::kRunning);
}

TEST(FramesJsonlTest, AbsentInputHoldsTheLastAction) {
  Runner runner = ExampleRunner();
  runner.Run(LeaderLine(5, {"0.1", "0.2", "0.3", "0.4", "0.5", "0.6"}));
  EXPECT_EQ(runner.Run(R"({"t_ns": 6, "inputs": {"leader": {"deviceio_joint_state": null}}})"),
            R"({"t_ns":6,"outputs":{"action":{"action_flat":[0.1,0.2,0.3,0.4,0.5,0.6]}}})"
            "\n");
  EXPECT_EQ(runner.Run(R"({"t_ns": 7})"), R"({"t_ns":7,"outputs":{"action":{"action_flat":[0.1,0.2,0.3,0.4,0.5,0.6]}}})"
                                          "\n");
  // A NaN position makes the source's joints absent for the frame, so the action holds too.
  EXPECT_EQ(runner.Run(LeaderLine(8, {"\"NaN\"", "1", "1", "1", "1", "1"})),
            R"({"t_ns":8,"outputs":{"action":{"action_flat":[0.1,0.2,0.3,0.4,0.5,0.6]}}})"
            "\n");
}

TEST(FramesJsonlTest, ResetClearsTheHeldAction) {
  Runner runner = ExampleRunner();
  runner.Run(LeaderLine(1, {"0.1", "0.2", "0.3", "0.4", "0.5", "0.6"}));
  EXPECT_EQ(runner.Run(R"({"t_ns": 2, "reset": true})"),
            R"({"t_ns":2,"outputs":{"action":{"action_flat":[0,0,0,0,0,0]}}})"
            "\n");
  EXPECT_TRUE(runner.context().reset);
  // A reset frame with a present input still emits the live values.
  EXPECT_EQ(runner.Run(LeaderLine(3, {"1", "2", "3", "4", "5", "-6.5"}, R"(, "reset": true)")),
            R"({"t_ns":3,"outputs":{"action":{"action_flat":[1,2,3,4,5,-6.5]}}})"
            "\n");
  runner.Run(R"({"t_ns": 4})");
  EXPECT_FALSE(runner.context().reset);
}

TEST(FramesJsonlTest, ParsesTheExecutionState) {
  Runner runner = ExampleRunner();
  const std::vector<std::pair<std::string, ExecutionState>> cases = {{"running", ExecutionState::kRunning},
                                                                     {"paused", ExecutionState::kPaused},
                                                                     {"stopped", ExecutionState::kStopped},
                                                                     {"unknown", ExecutionState::kUnknown}};
  int t_ns = 0;
  for (const auto& [name, state] : cases) {
    runner.Run(R"({"t_ns": )" + std::to_string(++t_ns) + R"(, "state": ")" + name + R"("})");
    EXPECT_EQ(runner.context().execution_state, state) << name;
  }
  EXPECT_THAT([&] { runner.Read(R"({"t_ns": 10, "state": "walking"})", 9); },
              ThrowsMessage<Error>(HasSubstr("frames.jsonl:9: key 'state': expected one of [running, paused, "
                                             "stopped, unknown], got the string \"walking\"")));
}

TEST(FramesJsonlTest, InvalidJointHoldsTheTargets) {
  Graph graph = ParsePipeline(R"(nodes:
  - {id: frame, kind: ValueInput, config: {type: TransformMatrix, optional: true}}
  - {id: src, kind: JointStateSource, config: {collection_id: d, joint_names: [a]}}
  - id: r
    kind: JointStateRetargeter
    config: {mode: joint, device_joints: [a]}
    inputs: {joints: [src, joints]}
outputs: {t: [r, joint_targets], frame: [frame, value]}
)",
                              "p.yaml");
  Runner runner(std::move(graph));
  EXPECT_EQ(runner.Run(R"({"t_ns": 3, "inputs": {"src": {"deviceio_joint_state": {"device_id": "d", "joints": [)"
                       R"({"name": "a", "position": 0.5, "velocity": 1, "effort": -2, "valid": true}],)"
                       R"( "sample_time_ns": 2}}}})"),
            R"({"t_ns":3,"outputs":{"t":{"a":0.5},"frame":null}})"
            "\n");
  // An invalid joint holds.
  EXPECT_EQ(runner.Run(R"({"t_ns": 4, "inputs": {"src": {"deviceio_joint_state": {"device_id": "d", "joints": [)"
                       R"({"name": "a", "position": 0.7, "valid": false}]}}}})"),
            R"({"t_ns":4,"outputs":{"t":{"a":0.5},"frame":null}})"
            "\n");
}

// A ValueInput of every slot kind, for the reader's and the writer's conversions.
GroupType EveryKindGroup() {
  return GroupType("every", {SlotType::Float("x"), SlotType::Int("count"), SlotType::Bool("flag"),
                             SlotType::Array("f32", DType::kFloat32, {3}),
                             SlotType::Array("f64", DType::kFloat64, {2, 2}),
                             SlotType::Array("i32", DType::kInt32, {2}),
                             SlotType::Array("i64", DType::kInt64, {1}),
                             SlotType::Array("u8", DType::kUInt8, {2}),
                             SlotType::Array("scalar", DType::kFloat32, {}),
                             SlotType::JointStateFrame("frame")});
}

Graph EveryKindGraph() {
  NodeRegistry registry;
  RegisterBuiltInKinds(registry);
  registry.Register("EveryKind", [](const std::string& id, ConfigReader& config) {
    config.ExpectKeys({});
    return std::make_unique<retarget::ValueInput>(id, EveryKindGroup(), /*optional=*/true);
  });
  registry.Register("FrameValue", [](const std::string& id, ConfigReader& config) {
    config.ExpectKeys({});
    return std::make_unique<retarget::ValueInput>(
        id, GroupType("frame_group", {SlotType::JointStateFrame("joint_state")}), /*optional=*/true);
  });
  return ParsePipeline(R"(nodes:
  - {id: every, kind: EveryKind}
  - {id: device, kind: FrameValue}
  - {id: anchor, kind: ValueInput, config: {type: TransformMatrix, optional: true}}
  - {id: named, kind: ValueInput, config: {joints: [p, q, r], optional: true}}
outputs:
  every: [every, value]
  device: [device, value]
  anchor: [anchor, value]
  named: [named, value]
)",
                       "types.yaml", registry);
}

constexpr const char* kEveryValue =
    R"({"x": 0.1, "count": -9007199254740993, "flag": true, "f32": [0.1, 1e-8, 3.4e38], "f64": [[0.1, 2], [3, 4.5]],)"
    R"( "i32": [-2147483648, 2147483647], "i64": [9223372036854775807], "u8": [0, 255], "scalar": 2.5,)"
    R"( "frame": {"device_id": "d\"q", "joints": [{"name": "j", "position": 1}]}})";

TEST(FramesJsonlTest, WritesEveryKindInShortestForm) {
  Runner runner(EveryKindGraph());
  const std::string line =
      std::string(R"({"t_ns": 42, "inputs": {"every": {"value": )") + kEveryValue +
      R"(}, "device": {"value": {"device_id": "leader", "joints": [{"name": "a", "position": -0.25, "velocity": 0.5},)"
      R"( {"name": "b", "position": "-Infinity", "effort": 3, "valid": false}], "sample_time_ns": 41}},)"
      R"( "anchor": {"value": {"transform_matrix": [[1, 0, 0, 0.1], [0, 1, 0, 0.2], [0, 0, 1, 0.3], [0, 0, 0, 1]]}},)"
      R"( "named": {"value": {"p": "NaN", "q": "Infinity", "r": "-Infinity"}}}})";
  EXPECT_EQ(runner.Run(line),
            R"({"t_ns":42,"outputs":{)"
            R"("every":{"x":0.1,"count":-9007199254740993,"flag":true,"f32":[0.1,1e-08,3.4e+38],)"
            R"("f64":[[0.1,2],[3,4.5]],"i32":[-2147483648,2147483647],"i64":[9223372036854775807],"u8":[0,255],)"
            R"("scalar":2.5,"frame":{"device_id":"d\"q","joints":[{"name":"j","position":1,"valid":true}],)"
            R"("sample_time_ns":42}},)"
            R"("device":{"joint_state":{"device_id":"leader","joints":[{"name":"a","position":-0.25,"velocity":0.5,)"
            R"("valid":true},{"name":"b","position":"-Infinity","effort":3,"valid":false}],"sample_time_ns":41}},)"
            R"("anchor":{"transform_matrix":[[1,0,0,0.1],[0,1,0,0.2],[0,0,1,0.3],[0,0,0,1]]},)"
            R"("named":{"p":"NaN","q":"Infinity","r":"-Infinity"}}})"
            "\n");
}

TEST(FramesJsonlTest, AcceptsFlatArraysIntegralFloatsAndBoolNumbers) {
  Runner runner(EveryKindGraph());
  EXPECT_EQ(runner.Run(R"({"t_ns": 1, "inputs": {"anchor": {"value": {"transform_matrix": )"
                       R"([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]}}, "every": {"value": null}}})"),
            R"({"t_ns":1,"outputs":{"every":null,"device":null,"anchor":{"transform_matrix":)"
            R"([[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]},"named":null}})"
            "\n");
  std::string value = kEveryValue;
  value.replace(value.find(R"("count": -9007199254740993)"), 26, R"("count": 3.0)");
  value.replace(value.find(R"("flag": true)"), 12, R"("flag": 0)");
  value.replace(value.find(R"("f64": [[0.1, 2], [3, 4.5]])"), 27, R"("f64": [0.1, 2, 3, 4.5])");
  const std::string out = runner.Run(R"({"t_ns": 2, "inputs": {"every": {"value": )" + value + "}}}");
  EXPECT_THAT(out, HasSubstr(R"("count":3,"flag":false,)"));
  EXPECT_THAT(out, HasSubstr(R"("f64":[[0.1,2],[3,4.5]])"));
}

// Every error names frames.jsonl and the line; `line` is parsed as line 7.
void ExpectFrameError(Runner& runner, const std::string& line, const std::string& expected) {
  EXPECT_THAT([&] { runner.Read(line, 7); }, ThrowsMessage<Error>(HasSubstr("frames.jsonl:7: " + expected))) << line;
}

TEST(FramesJsonlTest, LineErrors) {
  Runner runner = ExampleRunner();
  ExpectFrameError(runner, "", "empty line; expected a JSON object (one frame per line)");
  ExpectFrameError(runner, "  \r", "empty line");
  ExpectFrameError(runner, R"({"t_ns": 1)", "invalid JSON at column 11");
  ExpectFrameError(runner, "[1]", "expected a JSON object, got a list");
  ExpectFrameError(runner, R"({"t_ns": 1, "rest": true})",
                   "key 'rest' is unknown; expected one of [t_ns, reset, state, inputs]");
  ExpectFrameError(runner, R"({"reset": true})", "key 't_ns' is missing; expected an integer");
  ExpectFrameError(runner, R"({"t_ns": 1.5})", "key 't_ns': expected an integer (the frame time, ns), got 1.5");
  ExpectFrameError(runner, R"({"t_ns": "1"})", "key 't_ns': expected an integer (the frame time, ns), got the string "
                                               "\"1\"");
  ExpectFrameError(runner, R"({"t_ns": 18446744073709551615})", "key 't_ns': expected an integer");
  ExpectFrameError(runner, R"({"t_ns": 1, "reset": 1})", "key 'reset': expected true or false, got 1");
  ExpectFrameError(runner, R"({"t_ns": 1, "t_ns": 2})", "key 't_ns' is given twice in one object");
  ExpectFrameError(runner, R"({"t_ns": 1, "inputs": []})", "key 'inputs': expected an object of leaf node id");
  ExpectFrameError(runner, R"({"t_ns": 1, "inputs": {"leadr": {}}})",
                   "key 'inputs': unknown leaf node 'leadr'; the leaf nodes are [leader]");
  ExpectFrameError(runner, R"({"t_ns": 1, "inputs": {"leader_joints": {}}})",
                   "key 'inputs': node 'leader_joints' takes no external inputs (it is not a leaf); the leaf nodes are "
                   "[leader]");
  ExpectFrameError(runner, R"({"t_ns": 1, "inputs": {"leader": 3}})",
                   "leaf 'leader': expected an object of input name to value or null, got 3");
  ExpectFrameError(runner, R"({"t_ns": 1, "inputs": {"leader": {"joints": null}}})",
                   "leaf 'leader': unknown input 'joints'; its inputs are [deviceio_joint_state]");
  ExpectFrameError(runner, R"({"t_ns": 1, "inputs": {"leader": {"deviceio_joint_state": null,
                   "deviceio_joint_state": null}}})", "key 'deviceio_joint_state' is given twice in one object");
  ExpectFrameError(runner, std::string(kMaxFrameLineBytes + 1, ' '),
                   "the line is 16777217 bytes; a frame line holds at most 16777216");
  // After an error the reader goes on with the next line.
  EXPECT_EQ(runner.Run(LeaderLine(5, {"0.1", "0.2", "0.3", "0.4", "0.5", "0.6"})), kSixTenths);

  // Frame times are the graph's clock: they must increase, line by line.
  ExpectFrameError(runner, LeaderLine(5, {"0.1", "0.2", "0.3", "0.4", "0.5", "0.6"}),
                   "key 't_ns': 5 is not after the previous frame's 5; frame times must increase");
  ExpectFrameError(runner, LeaderLine(4, {"0.1", "0.2", "0.3", "0.4", "0.5", "0.6"}),
                   "key 't_ns': 4 is not after the previous frame's 5");
  EXPECT_EQ(runner.Run(LeaderLine(6, {"0.1", "0.2", "0.3", "0.4", "0.5", "0.6"})),
            R"({"t_ns":6,"outputs":{"action":{"action_flat":[0.1,0.2,0.3,0.4,0.5,0.6]}}})"
            "\n");
}

std::string DeviceLine(const std::string& frame) {
  return R"({"t_ns": 1, "inputs": {"leader": {"deviceio_joint_state": )" + frame + "}}}";
}

TEST(FramesJsonlTest, JointStateFrameErrors) {
  Runner runner = ExampleRunner();
  const std::string where = "leaf 'leader' input 'deviceio_joint_state'";
  ExpectFrameError(runner, DeviceLine("[]"), where + ": expected a joint-state frame");
  ExpectFrameError(runner, DeviceLine(R"({"joints": []})"), where + ": key 'device_id' is missing; expected a string");
  ExpectFrameError(runner, DeviceLine(R"({"device_id": 1, "joints": []})"),
                   where + " key 'device_id': expected a string, got 1");
  ExpectFrameError(runner, DeviceLine(R"({"device_id": "d", "joints": {}})"),
                   where + " key 'joints': expected a list of joints, got an object");
  ExpectFrameError(runner, DeviceLine(R"({"device_id": "d", "joints": [], "time": 1})"),
                   where + ": key 'time' is unknown; expected one of [device_id, joints, sample_time_ns]");
  ExpectFrameError(runner, DeviceLine(R"({"device_id": "d", "joints": [{"position": 1}]})"),
                   where + " joints[0]: key 'name' is missing; expected a string");
  ExpectFrameError(runner, DeviceLine(R"({"device_id": "d", "joints": [{"name": "a", "position": 1}, {"name": "b"}]})"),
                   where + R"( joints[1]: key 'position' is missing; expected a number (or "NaN")");
  ExpectFrameError(runner, DeviceLine(R"({"device_id": "d", "joints": [{"name": "a", "position": "nan"}]})"),
                   where + R"( joints[0] key 'position': expected a number (or "NaN", "Infinity", "-Infinity"), got )"
                           R"(the string "nan")");
  ExpectFrameError(runner, DeviceLine(R"({"device_id": "d", "joints": [{"name": "a", "position": 1, "valid": 1}]})"),
                   where + " joints[0] key 'valid': expected true or false, got 1");
  ExpectFrameError(runner, DeviceLine(R"({"device_id": "d", "joints": [{"name": "a", "position": 1, "vel": 1}]})"),
                   where + " joints[0]: key 'vel' is unknown; expected one of [name, position, velocity, effort, "
                           "valid]");
  ExpectFrameError(runner, DeviceLine(R"({"device_id": "d", "joints": [], "sample_time_ns": 0.5})"),
                   where + " key 'sample_time_ns': expected an integer, got 0.5");
  ExpectFrameError(runner, DeviceLine(R"({"device_id": "d", "joints": [{"name": "a", "position": 1},
                                         {"name": "b", "position": 2}, {"name": "a", "position": 3}]})"),
                   where + " key 'joints': joint 'a' is given twice in one frame");
  std::string many = R"({"device_id": "d", "joints": [)";
  for (std::size_t j = 0; j <= kMaxJointsPerFrame; ++j) {
    many += (j == 0 ? "" : ",") + std::string(R"({"name": "j)") + std::to_string(j) + R"(", "position": 0})";
  }
  ExpectFrameError(runner, DeviceLine(many + "]}"), where + " key 'joints': 1025 joints; a frame holds at most 1024");
}

TEST(FramesJsonlTest, SlotErrors) {
  Runner runner(EveryKindGraph());
  auto every = [](const std::string& from, const std::string& to) {
    std::string value = kEveryValue;
    value.replace(value.find(from), from.size(), to);
    return R"({"t_ns": 1, "inputs": {"every": {"value": )" + value + "}}}";
  };
  const std::string where = "leaf 'every' input 'value'";
  ExpectFrameError(runner, R"({"t_ns": 1, "inputs": {"every": {"value": [1]}}})",
                   where + ": expected an object of slot name to value (every {float x, int count");
  ExpectFrameError(runner, every(R"("x": 0.1, )", ""), where + ": slot 'x' is missing; expected float");
  ExpectFrameError(runner, every(R"("x": 0.1, )", R"("x": 0.1, "y": 2, )"),
                   where + ": slot 'y' is unknown; the slots are [x, count, flag, f32, f64, i32, i64, u8, scalar, "
                           "frame]");
  ExpectFrameError(runner, every(R"("x": 0.1)", R"("x": true)"),
                   where + R"( slot 'x': expected a number (or "NaN", "Infinity", "-Infinity"), got true)");
  ExpectFrameError(runner, every(R"("x": 0.1)", R"("x": null)"), where + " slot 'x': expected a number");
  ExpectFrameError(runner, every(R"("count": -9007199254740993)", R"("count": 1.5)"),
                   where + " slot 'count': expected an integer, got 1.5");
  ExpectFrameError(runner, every(R"("flag": true)", R"("flag": 2)"),
                   where + " slot 'flag': expected true or false (or 0 or 1), got 2");
  ExpectFrameError(runner, every(R"("f32": [0.1, 1e-8, 3.4e38])", R"("f32": [0.1, 1e-8])"),
                   where + " slot 'f32': expected a list of 3 (float32[3], nested by shape, or a flat list of 3), got "
                           "a list");
  ExpectFrameError(runner, every(R"("f32": [0.1, 1e-8, 3.4e38])", R"("f32": [0.1, 1e-8, 3.5e38])"),
                   where + R"( slot 'f32' element [2]: expected a number (or "NaN", "Infinity", "-Infinity") within )"
                           "float32 range, got 3.5e+38");
  ExpectFrameError(runner, every(R"("f64": [[0.1, 2], [3, 4.5]])", R"("f64": [[0.1, 2], [3]])"),
                   where + " slot 'f64' element [1]: expected a list of 2, got a list");
  ExpectFrameError(runner, every(R"("f64": [[0.1, 2], [3, 4.5]])", R"("f64": [[0.1, 2], [3, "x"]])"),
                   where + " slot 'f64' element [1][1]: expected a number");
  ExpectFrameError(runner, every(R"("f64": [[0.1, 2], [3, 4.5]])", R"("f64": [0.1, 2, 3, false])"),
                   where + " slot 'f64' element 3 of the flat list: expected a number");
  ExpectFrameError(runner, every(R"("i32": [-2147483648, 2147483647])", R"("i32": [-2147483649, 0])"),
                   where + " slot 'i32' element [0]: expected an integer in int32 range, got -2147483649");
  ExpectFrameError(runner, every(R"("u8": [0, 255])", R"("u8": [0, 256])"),
                   where + " slot 'u8' element [1]: expected an integer in [0, 255], got 256");
  ExpectFrameError(runner, every(R"("u8": [0, 255])", R"("u8": [0, 0.5])"),
                   where + " slot 'u8' element [1]: expected an integer in [0, 255], got 0.5");
  ExpectFrameError(runner, every(R"("scalar": 2.5)", R"("scalar": [2.5])"),
                   where + " slot 'scalar': expected a number");
  ExpectFrameError(runner, every(R"("position": 1)", R"("position": [1])"),
                   where + " slot 'frame' joints[0] key 'position': expected a number");
}

TEST(FramesJsonlTest, RequiredLeafInputs) {
  Graph graph = ParsePipeline("nodes:\n  - {id: anchor, kind: ValueInput, config: {type: TransformMatrix}}\n"
                              "outputs: {anchor: [anchor, value]}\n",
                              "p.yaml");
  Runner runner(std::move(graph));
  ExpectFrameError(runner, R"({"t_ns": 1})",
                   "leaf 'anchor' input 'value': is required every frame but is missing or null; expected transform "
                   "{float32[4,4] transform_matrix}");
  ExpectFrameError(runner, R"({"t_ns": 1, "inputs": {"anchor": {"value": null}}})",
                   "leaf 'anchor' input 'value': is required every frame");
  EXPECT_EQ(runner.Run(R"({"t_ns": 1, "inputs": {"anchor": {"value": {"transform_matrix": )"
                       R"([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}}}})"),
            R"({"t_ns":1,"outputs":{"anchor":{"transform_matrix":[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}}})"
            "\n");
}

TEST(FramesJsonlTest, RunsTheCliFixture) {
  // The fixture of tests/cli/cli_smoke_test.sh: positions, a null frame (hold), a reset, a paused frame.
  Runner runner = ExampleRunner();
  std::ifstream frames(TB_TEST_DATA_DIR "/so101_mirror.frames.jsonl");
  ASSERT_TRUE(frames.is_open());
  std::vector<std::string> out;
  for (std::string line; std::getline(frames, line);) out.push_back(runner.Run(line));
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out[1], R"({"t_ns":10000000,"outputs":{"action":{"action_flat":[0.1,0.2,0.3,0.4,0.5,0.6]}}})"
                    "\n");
  EXPECT_EQ(out[2], R"({"t_ns":20000000,"outputs":{"action":{"action_flat":[0,0,0,0,0,0]}}})"
                    "\n");
  EXPECT_EQ(out[3], R"({"t_ns":30000000,"outputs":{"action":{"action_flat":[-0.5,0.25,1.5,-1,0,0.75]}}})"
                    "\n");
  EXPECT_EQ(runner.context().execution_state, ExecutionState::kPaused);
}

TEST(FramesJsonlTest, AppendLineAppends) {
  Runner runner = ExampleRunner();
  runner.Run(LeaderLine(5, {"0.1", "0.2", "0.3", "0.4", "0.5", "0.6"}));
  FrameWriter writer(runner.graph());
  std::string out = "previous\n";
  writer.AppendLine(5, out);
  EXPECT_EQ(out, std::string("previous\n") + kSixTenths);
}

}  // namespace
}  // namespace tb::pipeline
