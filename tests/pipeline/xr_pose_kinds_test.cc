// The XR sources, transforms, Se3 retargeters and SO-101 clutch as pipeline-file kinds (retarget/pipeline/
// xr_pose_kinds.cc): defaults and every key, frames lines under upstream's input names, located errors.

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"
#include "retarget/graph/parameter_state.h"
#include "retarget/nodes/se3_retargeters.h"
#include "retarget/nodes/so101_clutch_retargeter.h"
#include "retarget/nodes/xr_pipelines.h"
#include "retarget/pipeline/frames_jsonl.h"
#include "retarget/pipeline/pipeline_file.h"

namespace tb::pipeline {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

// Frame values go through float32 slots.
constexpr double kFloat32Tol = 1e-6;

// ControllersSource -> ControllerTransform (world_T_anchor) -> Se3AbsRetargeter and SO101ClutchRetargeter.
constexpr const char* kControllerPipeline = R"(nodes:
  - id: controllers
    kind: ControllersSource
  - id: world_T_anchor
    kind: ValueInput
    config: {type: TransformMatrix}
  - id: moved
    kind: ControllerTransform
    inputs:
      controller_left: [controllers, controller_left]
      controller_right: [controllers, controller_right]
      transform: [world_T_anchor, value]
  - id: ee
    kind: Se3AbsRetargeter
    config: {input_device: controller_right, target_offset_roll: 0, zero_out_xy_rotation: false}
    inputs: {controller_right: [moved, controller_right]}
  - id: clutch
    kind: SO101ClutchRetargeter
    config:
      home_base_T_ee: [[1, 0, 0, 0.2], [0, 1, 0, 0], [0, 0, 1, 0.1], [0, 0, 0, 1]]
      controller_pose: aim
      position_scale: 0.5
      squeeze_threshold: 0.25
    inputs: {controller_right: [moved, controller_right]}
outputs:
  ee_pose: [ee, ee_pose]
  clutch_pose: [clutch, ee_pose]
)";

std::string ControllerLine(std::int64_t t_ns, double x, double squeeze) {
  const std::string pose = "[" + std::to_string(x) + ", 0, 0]";
  return R"({"t_ns": )" + std::to_string(t_ns) +
         R"(, "inputs": {"world_T_anchor": {"value": {"transform_matrix": [[1,0,0,1],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}},)"
         R"( "controllers": {"deviceio_controller_right": {)"
         R"("controller_grip_position": )" + pose + R"(, "controller_grip_orientation": [0, 0, 0, 1],)"
         R"( "controller_grip_is_valid": true, "controller_aim_position": )" + pose +
         R"(, "controller_aim_orientation": [0, 0, 0, 1], "controller_aim_is_valid": true,)"
         R"( "controller_primary_click": 0, "controller_secondary_click": 0, "controller_thumbstick_x": 0,)"
         R"( "controller_thumbstick_y": 0, "controller_thumbstick_click": 0, "controller_menu_click": 0,)"
         R"( "controller_squeeze_value": )" + std::to_string(squeeze) + R"(, "controller_trigger_value": 0}}}})";
}

TEST(XrPoseKindsTest, AControllerPipelineRunsFromFramesLines) {
  retarget::Graph graph = ParsePipeline(kControllerPipeline, "pipe.yaml");
  FrameReader reader(graph, "frames.jsonl");
  graph.Compute(reader.ReadLine(ControllerLine(0, 0.1, 0.0), 1));
  const std::span<const float> ee = graph.output("ee_pose").array<float>(0);
  EXPECT_NEAR(ee[0], 1.1, kFloat32Tol);  // the anchor is 1 m out in x
  EXPECT_NEAR(ee[6], 1.0, kFloat32Tol);
  EXPECT_NEAR(graph.output("clutch_pose").array<float>(0)[0], 0.2, kFloat32Tol);  // released: home
  graph.Compute(reader.ReadLine(ControllerLine(1, 0.1, 0.3), 2));                   // 0.3 > 0.25: latched
  graph.Compute(reader.ReadLine(ControllerLine(2, 0.5, 0.3), 3));
  EXPECT_NEAR(graph.output("clutch_pose").array<float>(0)[0], 0.2 + 0.5 * 0.4, kFloat32Tol);
  EXPECT_NEAR(graph.output("clutch_pose").array<float>(0)[2], 0.1, kFloat32Tol);
}

TEST(XrPoseKindsTest, DefaultsAreUpstreams) {
  retarget::Graph graph = ParsePipeline(R"(nodes:
  - {id: abs, kind: Se3AbsRetargeter}
  - {id: rel, kind: Se3RelRetargeter}
  - {id: clutch, kind: SO101ClutchRetargeter}
  - {id: pedals, kind: Generic3AxisPedalSource}
  - {id: head, kind: HeadSource}
  - {id: body, kind: FullBodySource}
  - {id: hands, kind: HandsSource}
outputs:
  a: [abs, ee_pose]
  r: [rel, ee_delta]
  c: [clutch, ee_pose]
  p: [pedals, pedals]
  h: [head, head]
  b: [body, full_body]
  l: [hands, hand_left]
)",
                                        "pipe.yaml");
  const auto& abs = dynamic_cast<const retarget::Se3AbsRetargeter&>(graph.FindNode("abs"));
  EXPECT_EQ(abs.config().input_device, "hand_right");
  EXPECT_EQ(abs.config().target_offset_roll, 90.0);
  EXPECT_TRUE(abs.config().zero_out_xy_rotation);
  const auto& rel = dynamic_cast<const retarget::Se3RelRetargeter&>(graph.FindNode("rel"));
  EXPECT_EQ(rel.config().delta_pos_scale_factor, 10.0);
  EXPECT_EQ(rel.config().alpha_rot, 0.5);
  EXPECT_EQ(graph.FindNode("clutch").InputNames(),
            (std::vector<std::string>{"controller_right", "measured_base_T_ee", "engage_permitted"}));
}

TEST(XrPoseKindsTest, ParameterConfigPathStartsFromTheSavedValues) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "xr_pose_kinds_params";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "ee.json") << R"({"position_offset_xyz": [0, 0, 0.25]})";
  std::ofstream(dir / "pipe.yaml") << R"(nodes:
  - id: ee
    kind: Se3AbsRetargeter
    config: {input_device: controller_left, parameter_config_path: ee.json}
  - id: other
    kind: Se3AbsRetargeter
    config: {input_device: controller_left, parameter_config_path: missing.json}
outputs: {a: [ee, ee_pose], b: [other, ee_pose]}
)";
  retarget::Graph graph = LoadPipelineFile(dir / "pipe.yaml");
  const auto offset = std::get<std::vector<double>>(graph.FindNode("ee").parameter_state()->Get("position_offset_xyz"));
  EXPECT_EQ(offset, (std::vector<double>{0, 0, 0.25}));
  const auto defaults =
      std::get<std::vector<double>>(graph.FindNode("other").parameter_state()->Get("position_offset_xyz"));
  EXPECT_EQ(defaults, (std::vector<double>{0, 0, 0}));
}

// The bundled Franka stack pipeline file and the C++ builder (the docs' Python, line for line) are one graph: the
// same action, bit for bit, on the same frames -- the controller moving and pulled, the anchor shifted.
TEST(XrPoseKindsTest, TheFrankaStackFileAndBuilderAgree) {
  retarget::Graph file = LoadPipelineFile(std::string(TB_SOURCE_DIR) + "/scenes/pipelines/franka_stack_xr.yaml");
  retarget::Graph built = retarget::BuildFrankaStackPipeline();
  FrameReader file_reader(file, "frames.jsonl");
  FrameReader built_reader(built, "frames.jsonl");
  for (int k = 0; k < 20; ++k) {
    const double squeeze = k < 10 ? 0.0 : 1.0;
    const std::string line = ControllerLine(k, 0.01 * k, squeeze);
    file.Compute(file_reader.ReadLine(line, static_cast<std::size_t>(k + 1)));
    built.Compute(built_reader.ReadLine(line, static_cast<std::size_t>(k + 1)));
    const std::span<const float> a = file.output("action").array<float>(0);
    const std::span<const float> b = built.output("action").array<float>(0);
    ASSERT_EQ(a.size(), 8u);
    EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin())) << "frame " << k;
    EXPECT_NEAR(a[0], 1.0 + 0.01 * k, kFloat32Tol);  // the anchor is 1 m out in x
  }
}

void ExpectPipelineError(const std::string& text, const std::string& expected) {
  EXPECT_THAT([&] { ParsePipeline(text, "pipe.yaml"); }, ThrowsMessage<Error>(HasSubstr(expected))) << text;
}

TEST(XrPoseKindsTest, BadConfigurationsAreLocated) {
  ExpectPipelineError(R"(nodes:
  - id: ee
    kind: Se3AbsRetargeter
    config: {input_device: controller_right, target_offset_rol: 10}
outputs: {a: [ee, ee_pose]}
)",
                      "pipe.yaml:4: node 'ee': config key 'target_offset_rol' is unknown; expected one of [input_device,");
  ExpectPipelineError(R"(nodes:
  - id: ee
    kind: Se3AbsRetargeter
    config: {input_device: joystick}
outputs: {a: [ee, ee_pose]}
)",
                      "node 'ee': config key 'input_device'");
  ExpectPipelineError(R"(nodes:
  - id: clutch
    kind: SO101ClutchRetargeter
    config:
      home_base_T_ee: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
outputs: {c: [clutch, ee_pose]}
)",
                      "pipe.yaml:5: node 'clutch': config key 'home_base_T_ee': expected a 4x4 matrix");
  ExpectPipelineError(R"(nodes:
  - id: clutch
    kind: SO101ClutchRetargeter
    config:
      home_base_T_ee: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, -1, 0], [0, 0, 0, 1]]
outputs: {c: [clutch, ee_pose]}
)",
                      "node 'clutch': SO101ClutchRetargeter(): node 'clutch': home_base_T_ee's rotation block must "
                      "be a proper rotation");
  ExpectPipelineError(R"(nodes:
  - id: clutch
    kind: SO101ClutchRetargeter
    config: {position_scale: 0}
outputs: {c: [clutch, ee_pose]}
)",
                      "position_scale must be positive and finite, got: 0");
  ExpectPipelineError(R"(nodes:
  - id: clutch
    kind: SO101ClutchRetargeter
    config: {controller_pose: palm}
outputs: {c: [clutch, ee_pose]}
)",
                      "config key 'controller_pose'");
  ExpectPipelineError(R"(nodes:
  - id: moved
    kind: ControllerTransform
    config: {frame: world}
outputs: {c: [moved, controller_left]}
)",
                      "node 'moved': config key 'frame' is unknown; this kind takes no config");
}

}  // namespace
}  // namespace tb::pipeline
