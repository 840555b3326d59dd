// libFuzzer target for the JSON-lines frames reader (retarget/pipeline/frames_jsonl.h): any byte string, read as
// one frame line and then line by line as a frames stream, against one graph built once: the example SO-101 joint
// mirror (scenes/pipelines/so101_joint_mirror.yaml) with an ee_pose branch on its leader, and a leaf of every slot
// kind (see kPipeline). ReadLine must either fill the leaf inputs or throw a std::exception -- never crash, read out
// of bounds or loop -- and a line it accepts must compute (Compute only throws for a missing required input, which
// the reader already rejects, or a node bug) and write an output line that is valid JSON. Every input starts with
// a reset frame, so a finding does not depend on earlier inputs.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <memory>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "retarget/graph/graph.h"
#include "retarget/graph/tensor_types.h"
#include "retarget/nodes/value_input.h"
#include "retarget/pipeline/frames_jsonl.h"
#include "retarget/pipeline/node_registry.h"
#include "retarget/pipeline/pipeline_file.h"

namespace {

using tb::pipeline::ConfigReader;
using tb::pipeline::FrameReader;
using tb::pipeline::FrameWriter;
using tb::pipeline::NodeRegistry;
using tb::retarget::ComputeContext;
using tb::retarget::DType;
using tb::retarget::Graph;
using tb::retarget::GroupType;
using tb::retarget::SlotType;

// One graph, so that each line is parsed once: the example pipeline scenes/pipelines/so101_joint_mirror.yaml
// (leader -> leader_joints -> action_reorderer, without its comments); the ee_pose branch of
// scenes/pipelines/so101_ee_pose.yaml on the same leader (forward kinematics, a clutch, the rate limiters; the URDF
// path resolves against the source name, in scenes/pipelines/); and a ValueInput of every slot kind and dtype (as
// tests/pipeline/frames_jsonl_test.cc), a bare joint-state group and each built-in ValueInput group.
constexpr const char* kPipeline = R"(nodes:
  - id: leader
    kind: JointStateSource
    config:
      collection_id: so101_leader
      joint_names: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]
  - id: leader_joints
    kind: JointStateRetargeter
    config:
      mode: joint
      device_joints: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]
    inputs:
      joints: [leader, joints]
  - id: action_reorderer
    kind: TensorReorderer
    config:
      inputs:
        - name: joint_targets
          type: scalar
          elements: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]
      output_order: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]
    inputs:
      joint_targets: [leader_joints, joint_targets]

  - id: leader_ee
    kind: JointStateRetargeter
    config:
      mode: ee_pose
      device_joints: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]
      urdf_path: ../so101_leader.urdf
      ee_link: gripper_frame_link
      gripper_joint: gripper
      gripper_open: 1.0
      gripper_close: 0.0
      clutch: true
    inputs:
      joints: [leader, joints]
  - id: harness
    kind: EePoseRateLimiter
    config: {reject_linear_velocity: 2.0, reject_angular_velocity: 10.0, max_consecutive_rejections: 3}
    inputs:
      ee_pose: [leader_ee, ee_pose]
  - id: joint_harness
    kind: JointRateLimiter
    config:
      joint_names: [shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper]
      joint_velocity_overrides: {gripper: 4.0}
      reject_joint_velocity: 20.0
    inputs:
      joint_targets: [leader, joints]

  - {id: every, kind: EveryKind}
  - {id: device, kind: FrameValue}
  - {id: anchor, kind: ValueInput, config: {type: TransformMatrix, optional: true}}
  - {id: hand, kind: ValueInput, config: {type: HandInput, optional: true}}
  - {id: head, kind: ValueInput, config: {type: HeadInput, optional: true}}
  - {id: controller, kind: ValueInput, config: {type: ControllerInput, optional: true}}
  - {id: body, kind: ValueInput, config: {type: FullBodyInput, optional: true}}
  - {id: pedal, kind: ValueInput, config: {type: Generic3AxisPedalInput, optional: true}}
  - {id: named, kind: ValueInput, config: {joints: [p, q, r], optional: true}}
outputs:
  action: [action_reorderer, output]
  ee_pose: [harness, ee_pose]
  commanded: [leader_ee, ee_pose]
  gripper: [leader_ee, gripper_command]
  joints: [joint_harness, joint_targets]
  every: [every, value]
  device: [device, value]
  anchor: [anchor, value]
  hand: [hand, value]
  head: [head, value]
  controller: [controller, value]
  body: [body, value]
  pedal: [pedal, value]
  named: [named, value]
)";

GroupType EveryKindGroup() {
  return GroupType("every", {SlotType::Float("x"), SlotType::Int("count"), SlotType::Bool("flag"),
                             SlotType::Array("f32", DType::kFloat32, {3}),
                             SlotType::Array("f64", DType::kFloat64, {2, 2}),
                             SlotType::Array("i32", DType::kInt32, {2}),
                             SlotType::Array("i64", DType::kInt64, {1}),
                             SlotType::Array("u8", DType::kUInt8, {2, 1, 2}),
                             SlotType::Array("scalar", DType::kFloat32, {}),
                             SlotType::JointStateFrame("frame")});
}

// The built-in kinds and the two test kinds above.
NodeRegistry Registry() {
  NodeRegistry registry;
  tb::pipeline::RegisterBuiltInKinds(registry);
  registry.Register("EveryKind", [](const std::string& id, ConfigReader& config) {
    config.ExpectKeys({});
    return std::make_unique<tb::retarget::ValueInput>(id, EveryKindGroup(), /*optional=*/true);
  });
  registry.Register("FrameValue", [](const std::string& id, ConfigReader& config) {
    config.ExpectKeys({});
    return std::make_unique<tb::retarget::ValueInput>(
        id, GroupType("frame_group", {SlotType::JointStateFrame("joint_state")}), /*optional=*/true);
  });
  return registry;
}

// A graph with its reader and writer (which point at it: not movable).
struct Harness {
  Harness(Graph built, std::string source) : graph(std::move(built)), reader(graph, std::move(source)), writer(graph) {}
  Harness(const Harness&) = delete;
  Harness& operator=(const Harness&) = delete;

  Graph graph;
  FrameReader reader;
  FrameWriter writer;
  std::string out;
};

std::unique_ptr<Harness> MakeHarness() {
  try {
    const NodeRegistry registry = Registry();
    return std::make_unique<Harness>(
        tb::pipeline::ParsePipeline(kPipeline, TB_SOURCE_DIR "/scenes/pipelines/fuzz_frames.yaml", registry),
        "fuzz.frames.jsonl");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "frames_reader_fuzz: cannot build the graph: %s\n", e.what());
    std::abort();
  }
}

// Reads one line; if the reader accepts it, computes the frame and checks the output line.
void Feed(Harness& harness, std::string_view line, std::size_t line_number) {
  ComputeContext context;
  try {
    context = harness.reader.ReadLine(line, line_number);
  } catch (const std::exception&) {
    return;  // rejected line: the expected outcome for most fuzz inputs
  }
  harness.graph.Compute(context);  // an exception here escapes: a finding
  harness.out.clear();
  harness.writer.AppendLine(context.graph_time.sim_time_ns, harness.out);
  if (harness.out.empty() || harness.out.back() != '\n') std::abort();
  if (!nlohmann::json::accept(std::string_view(harness.out).substr(0, harness.out.size() - 1))) {
    std::fprintf(stderr, "frames_reader_fuzz: the output line is not JSON: %s", harness.out.c_str());
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::unique_ptr<Harness> harness = MakeHarness();
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  // A fresh episode: every node drops the state of earlier inputs (every leaf input of the graph is optional).
  ComputeContext reset;
  reset.reset = true;
  reset.execution_state = tb::retarget::ExecutionState::kRunning;
  harness->graph.Compute(reset);

  Feed(*harness, text, 1);  // the whole input as one line (line breaks are JSON whitespace)
  if (text.find('\n') == std::string_view::npos) return 0;
  std::size_t line_number = 0;  // then as a stream, one frame per line, as `teleopbench retarget --frames` reads
  for (std::size_t start = 0; start < text.size();) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    Feed(*harness, text.substr(start, end - start), ++line_number);
    start = end + 1;
  }
  return 0;
}
