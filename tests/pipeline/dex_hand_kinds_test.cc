// The pipeline-file kinds DexHandRetargeter and DexBiManualRetargeter (retarget/pipeline/dex_hand_kinds.cc): the
// bundled pipeline, every key, paths relative to the pipeline file, and bad configs refused with the file, line,
// node and key.

#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"
#include "retarget/graph/graph.h"
#include "retarget/graph/parameter_state.h"
#include "retarget/nodes/dex_hand_retargeter.h"
#include "retarget/pipeline/parameter_file.h"
#include "retarget/pipeline/pipeline_file.h"
#include "tests/support/scratch_dir.h"

namespace tb::pipeline {
namespace {

using retarget::DexBiManualRetargeter;
using retarget::DexHandRetargeter;
using retarget::Graph;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

// A pipeline "in" scenes/pipelines/, so relative paths resolve as in a bundled file.
std::string PipelineSource() { return std::string(TB_SOURCE_DIR) + "/scenes/pipelines/test.yaml"; }

Graph Parse(const std::string& text) { return ParsePipeline(text, PipelineSource()); }

void ExpectPipelineError(const std::string& text, const std::string& expected) {
  EXPECT_THAT([&] { Parse(text); }, ThrowsMessage<Error>(HasSubstr(expected))) << text;
}

template <typename NodeT>
const NodeT& NodeOf(Graph& graph, std::string_view id) {
  return dynamic_cast<const NodeT&>(graph.FindNode(id));
}

TEST(DexHandKindsTest, BundledPipelineLoads) {
  Graph graph = LoadPipelineFile(std::string(TB_SOURCE_DIR) + "/scenes/pipelines/leap_hand_right_dex.yaml");
  const auto& node = NodeOf<DexHandRetargeter>(graph, "leap_right");
  EXPECT_FALSE(node.is_left());
  EXPECT_EQ(node.output_names().size(), 16u);
  EXPECT_EQ(node.transform()(0, 1), -1.0);
  EXPECT_EQ(node.transform()(2, 2), -1.0);
  EXPECT_EQ(node.retargeting_config().type, dex::RetargetingType::kVector);
}

constexpr const char* kOneHand = R"(nodes:
  - id: hand
    kind: DexHandRetargeter
    config:
      hand_retargeting_config: ../hands/leap_hand/leap_hand_right_dexpilot.yml
      hand_joint_names: ['1', '0']
      handtracking_to_baselink_frame_transform: [0, -1, 0, -1, 0, 0, 0, 0, -1]
      hand_side: Right
outputs: {joints: [hand, hand_joints]}
)";

TEST(DexHandKindsTest, EveryKey) {
  Graph graph = Parse(kOneHand);
  const auto& node = NodeOf<DexHandRetargeter>(graph, "hand");
  EXPECT_FALSE(node.is_left());
  EXPECT_THAT(node.output_names(), ElementsAre("1", "0"));
  EXPECT_EQ(node.retargeting_config().type, dex::RetargetingType::kDexPilot);
  EXPECT_EQ(node.transform()(1, 0), -1.0);
  // No hand_urdf: the YAML's urdf_path, relative to the YAML.
  EXPECT_EQ(node.retargeting().kinematics().model().source(),
            std::string(TB_SOURCE_DIR) + "/scenes/hands/leap_hand/leap_hand_right.urdf");
}

TEST(DexHandKindsTest, Defaults) {
  Graph graph = Parse(R"(nodes:
  - id: hand
    kind: DexHandRetargeter
    config: {hand_retargeting_config: ../hands/leap_hand/leap_hand_left.yml}
outputs: {joints: [hand, hand_joints]}
)");
  const auto& node = NodeOf<DexHandRetargeter>(graph, "hand");
  EXPECT_TRUE(node.is_left());  // upstream's default side
  EXPECT_TRUE(node.transform().isIdentity());
  EXPECT_EQ(node.output_names(), node.dof_names());
}

TEST(DexHandKindsTest, BimanualKind) {
  Graph graph = Parse(R"(nodes:
  - id: hands
    kind: DexBiManualRetargeter
    config:
      left_config:
        hand_retargeting_config: ../hands/leap_hand/leap_hand_left.yml
        hand_urdf: ../hands/leap_hand/leap_hand_left.urdf
        hand_side: left
      right_config:
        hand_retargeting_config: ../hands/leap_hand/leap_hand_right_dexpilot.yml
        handtracking_to_baselink_frame_transform: [[0, -1, 0], [-1, 0, 0], [0, 0, -1]]
      target_joint_names: ['15', '1']
outputs: {joints: [hands, hand_joints]}
)");
  const auto& node = NodeOf<DexBiManualRetargeter>(graph, "hands");
  EXPECT_THAT(node.target_joint_names(), ElementsAre("15", "1"));
  EXPECT_TRUE(node.left().is_left());
  EXPECT_EQ(node.right().retargeting_config().type, dex::RetargetingType::kDexPilot);
  EXPECT_EQ(node.right().transform()(0, 1), -1.0);
  EXPECT_TRUE(node.left().transform().isIdentity());
}

// As upstream's ParameterState(config_file=...): the saved values when the file exists, the config's otherwise.
TEST(DexHandKindsTest, ParameterFileIsLoadedWhenItExists) {
  const tb::testing::ScratchDir dir;
  const std::string path = (dir.path() / "params.json").string();
  const auto with_file = [&] {
    std::string text = kOneHand;
    return text.replace(text.find("      hand_side"), 0, "      parameter_config_path: " + path + "\n");
  };
  {
    Graph graph = Parse(with_file());
    retarget::ParameterState& parameters = *graph.FindNode("hand").parameter_state();
    EXPECT_EQ(std::get<double>(parameters.Get("scaling_factor")), 1.6);  // no file yet
    parameters.Set("scaling_factor", 1.3);
    SaveParameterFile(parameters, path);
  }
  Graph graph = Parse(with_file());
  EXPECT_EQ(std::get<double>(graph.FindNode("hand").parameter_state()->Get("scaling_factor")), 1.3);
}

TEST(DexHandKindsErrorTest, BadConfigsNameFileLineNodeAndKey) {
  const std::string source = PipelineSource();
  ExpectPipelineError(R"(nodes:
  - id: hand
    kind: DexHandRetargeter
    config: {hand_urdf: x.urdf}
outputs: {joints: [hand, hand_joints]}
)",
                      source + ":4: node 'hand': config key 'hand_retargeting_config' is missing");
  ExpectPipelineError(R"(nodes:
  - id: hand
    kind: DexHandRetargeter
    config:
      hand_retargeting_config: ../hands/leap_hand/leap_hand_right.yml
      scaling_factor: 1.2
outputs: {joints: [hand, hand_joints]}
)",
                      "node 'hand': config key 'scaling_factor' is unknown");
  ExpectPipelineError(R"(nodes:
  - id: hand
    kind: DexHandRetargeter
    config:
      hand_retargeting_config: ../hands/leap_hand/leap_hand_right.yml
      handtracking_to_baselink_frame_transform: [1, 0, 0, 1]
outputs: {joints: [hand, hand_joints]}
)",
                      "config key 'handtracking_to_baselink_frame_transform': expected a 3x3 matrix");
  ExpectPipelineError(R"(nodes:
  - id: hand
    kind: DexHandRetargeter
    config:
      hand_retargeting_config: ../hands/leap_hand/missing.yml
outputs: {joints: [hand, hand_joints]}
)",
                      "missing.yml");
  ExpectPipelineError(R"(nodes:
  - id: hands
    kind: DexBiManualRetargeter
    config:
      left_config: {hand_retargeting_config: ../hands/leap_hand/leap_hand_left.yml, hand_urdff: x}
      right_config: {hand_retargeting_config: ../hands/leap_hand/leap_hand_right.yml}
      target_joint_names: ['1']
outputs: {joints: [hands, hand_joints]}
)",
                      "config key 'left_config.hand_urdff' is unknown");
  ExpectPipelineError(R"(nodes:
  - id: hands
    kind: DexBiManualRetargeter
    config:
      left_config: ../hands/leap_hand/leap_hand_left.yml
      right_config: {hand_retargeting_config: ../hands/leap_hand/leap_hand_right.yml}
      target_joint_names: ['1']
outputs: {joints: [hands, hand_joints]}
)",
                      "config key 'left_config': expected a mapping");
}

}  // namespace
}  // namespace tb::pipeline
