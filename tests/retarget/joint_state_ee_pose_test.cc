// JointStateRetargeter ee_pose mode: upstream's TestEePoseMode, TestEeClutch and test_ee_pipeline_action_width
// (test_joint_state_retargeter.py in NVIDIA/IsaacTeleop@eb2cbd57:src/core/retargeting_engine_tests/python/),
// further cases whose expected values come from running upstream's code, and teleopbench's deviations:
// chain joints must be device joints, and with clutch a non-RUNNING frame holds the last engaged pose.

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"
#include "retarget/core/pose.h"
#include "retarget/graph/graph.h"
#include "retarget/graph/parameter_state.h"
#include "retarget/nodes/joint_state_retargeter.h"
#include "retarget/nodes/tensor_reorderer.h"

namespace tb::retarget {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

// The pose is float32, as upstream's: positions of about 0.3 m carry ~3e-8 of rounding.
constexpr double kPoseTol = 1e-6;
constexpr double kUpstreamTol = 1e-5;  // upstream's own tolerance for these cases
const std::string kMiniUrdf = std::string(TB_TEST_DATA_DIR) + "/mini_2dof.urdf";

JointStateRetargeterConfig MiniConfig(bool clutch = false) {
  JointStateRetargeterConfig config;
  config.device_joints = {"j1", "j2", "gripper"};
  config.urdf_path = kMiniUrdf;
  config.ee_link = "tool";
  config.clutch = clutch;
  return config;
}

ComputeContext Context(ExecutionState state = ExecutionState::kRunning, bool reset = false) {
  return {GraphTime{0, 0}, reset, state};
}

// One ee_pose retargeter whose inputs are fed from outside.
class EeGraph {
 public:
  explicit EeGraph(JointStateRetargeterConfig config) {
    GraphBuilder builder;
    NodeHandle handle = builder.Add<JointStateRetargeter>("leader", JointStateRetargeterMode::kEePose, std::move(config));
    node_ = &static_cast<JointStateRetargeter&>(handle.mutable_node());
    graph_ = std::make_unique<Graph>(std::move(builder).Build(OutputCombiner(
        {{"ee_pose", handle.Output("ee_pose")}, {"gripper", handle.Output("gripper_command")}})));
  }
  /// One frame: `joints` empty means absent; `robot_ee` (a translation) is fed when given.
  Pose Run(const std::vector<double>& joints, ComputeContext context = Context(),
                            const std::vector<double>& robot_ee = {}) {
    if (!joints.empty()) {
      GroupBuffer& in = graph_->leaf_input(graph_->FindLeafInput("leader", "joints"));
      for (std::size_t i = 0; i < joints.size(); ++i) in.set_float(i, joints[i]);
    }
    if (!robot_ee.empty()) {
      std::span<float> m = graph_->leaf_input(graph_->FindLeafInput("leader", "robot_ee_pos")).mutable_array<float>(0);
      for (std::size_t i = 0; i < 16; ++i) m[i] = (i % 5 == 0) ? 1.0f : 0.0f;  // identity rotation
      m[3] = static_cast<float>(robot_ee[0]);
      m[7] = static_cast<float>(robot_ee[1]);
      m[11] = static_cast<float>(robot_ee[2]);
    }
    graph_->Compute(context);
    std::span<const float> pose = graph_->output("ee_pose").array<float>(0);
    Pose out{};
    for (std::size_t i = 0; i < 7; ++i) out[i] = pose[i];
    return out;
  }
  double gripper() const { return graph_->output("gripper").float_at(0); }
  JointStateRetargeter& node() { return *node_; }

 private:
  std::unique_ptr<Graph> graph_;
  JointStateRetargeter* node_;
};

void ExpectPosition(const Pose& pose, double x, double y, double z, double tol) {
  EXPECT_NEAR(pose[0], x, tol);
  EXPECT_NEAR(pose[1], y, tol);
  EXPECT_NEAR(pose[2], z, tol);
}

TEST(JointStateEePoseTest, RequiresUrdfAndEeLink) {
  JointStateRetargeterConfig config = MiniConfig();
  config.urdf_path.reset();
  EXPECT_THAT([&] { JointStateRetargeter("leader", JointStateRetargeterMode::kEePose, config); },
              ThrowsMessage<Error>(HasSubstr("ee_pose mode requires urdf_path and ee_link")));
}

TEST(JointStateEePoseTest, OutputSpecIsPosePlusGripper) {
  JointStateRetargeter node("leader", JointStateRetargeterMode::kEePose, MiniConfig());
  ASSERT_EQ(node.outputs().size(), 2u);
  EXPECT_EQ(node.outputs()[0].name, "ee_pose");
  EXPECT_EQ(node.outputs()[0].type.slot(0).DescribeType(), "float32[7]");
  EXPECT_EQ(node.outputs()[1].name, "gripper_command");
  EXPECT_EQ(node.outputs()[1].type.slot(0).name(), "gripper_value");
  EXPECT_EQ(node.inputs().size(), 1u);  // robot_ee_pos only with clutch
}

TEST(JointStateEePoseTest, FkAtZeroIsAUnitQuaternionPose) {
  EeGraph graph(MiniConfig());
  const Pose pose = graph.Run({0.0, 0.0, 0.0});
  const Pose expected{0.2, 0, 0.1, 0, 0, 0, 1};
  for (std::size_t i = 0; i < 7; ++i) EXPECT_NEAR(pose[i], expected[i], kPoseTol) << i;
}

TEST(JointStateEePoseTest, FkMovesWithJoints) {
  EeGraph graph(MiniConfig());
  const Pose pose = graph.Run({M_PI / 2, 0.0, 0.0});
  ExpectPosition(pose, 0.0, 0.2, 0.1, kPoseTol);
  EXPECT_NEAR(pose[5], std::sqrt(0.5), kPoseTol);
  EXPECT_NEAR(pose[6], std::sqrt(0.5), kPoseTol);
}

TEST(JointStateEePoseTest, GripperRawPassThroughNormalisedAndInverted) {
  EeGraph raw(MiniConfig());
  raw.Run({0.0, 0.0, 0.42});
  EXPECT_DOUBLE_EQ(raw.gripper(), 0.42);

  JointStateRetargeterConfig config = MiniConfig();
  config.gripper_open = 0.0;
  config.gripper_close = 2.0;
  EeGraph normalised(config);
  normalised.Run({0.0, 0.0, 1.0});
  EXPECT_DOUBLE_EQ(normalised.gripper(), 0.5);
  normalised.Run({0.0, 0.0, 3.0});
  EXPECT_DOUBLE_EQ(normalised.gripper(), 1.0);  // clamped

  config.gripper_open = 2.0;
  config.gripper_close = 0.0;
  EeGraph inverted(config);
  inverted.Run({0.0, 0.0, 0.5});
  EXPECT_DOUBLE_EQ(inverted.gripper(), 0.75);

  config.gripper_open = 1.0;
  config.gripper_close = 1.0;
  EeGraph equal(config);
  equal.Run({0.0, 0.0, 0.3});
  EXPECT_DOUBLE_EQ(equal.gripper(), 0.3);  // open == close: raw
}

TEST(JointStateEePoseTest, GripperParametersAreTunable) {
  EeGraph graph(MiniConfig());
  ParameterState& parameters = *graph.node().parameter_state();
  parameters.Set({{"gripper_open", ParameterValue{0.0}}, {"gripper_close", ParameterValue{2.0}},
                  {"gripper_normalize", ParameterValue{true}}});
  graph.Run({0.0, 0.0, 1.0});
  EXPECT_DOUBLE_EQ(graph.gripper(), 0.5);
}

TEST(JointStateEePoseTest, MissingGripperJointGivesZero) {
  JointStateRetargeterConfig config = MiniConfig();
  config.device_joints = {"j1", "j2"};
  EeGraph graph(config);
  graph.Run({0.1, 0.2});
  EXPECT_DOUBLE_EQ(graph.gripper(), 0.0);
}

TEST(JointStateEePoseTest, ChainJointsMustBeDeviceJoints) {
  JointStateRetargeterConfig config = MiniConfig();
  config.device_joints = {"j1", "j_2_typo", "gripper"};
  EXPECT_THAT([&] { JointStateRetargeter("leader", JointStateRetargeterMode::kEePose, config); },
              ThrowsMessage<Error>(AllOf(HasSubstr("URDF joints [j2] on the chain to 'tool' are not device joints"),
                                         HasSubstr("device_joints is [j1, j_2_typo, gripper]"))));
}

TEST(JointStateEePoseTest, UnknownEeLinkListsTheLinks) {
  JointStateRetargeterConfig config = MiniConfig();
  config.ee_link = "toool";
  EXPECT_THAT([&] { JointStateRetargeter("leader", JointStateRetargeterMode::kEePose, config); },
              ThrowsMessage<Error>(AllOf(HasSubstr("ee_link 'toool' not found in URDF"),
                                         HasSubstr("its links are [base, l1, tool]"))));
}

TEST(JointStateEePoseTest, AnEeLinkThatCannotMoveIsRefused) {
  JointStateRetargeterConfig config = MiniConfig();
  config.ee_link = "base";  // the root: a constant pose, whatever the device does
  EXPECT_THAT([&] { JointStateRetargeter("leader", JointStateRetargeterMode::kEePose, config); },
              ThrowsMessage<Error>(HasSubstr("ee_link 'base' has no movable joint between it and the URDF root "
                                             "'base', so its pose would never change")));
}

TEST(JointStateEePoseTest, JointModeFieldsAreRejected) {
  JointStateRetargeterConfig config = MiniConfig();
  config.scale = {{"j1", 2.0}};
  EXPECT_THAT([&] { JointStateRetargeter("leader", JointStateRetargeterMode::kEePose, config); },
              ThrowsMessage<Error>(HasSubstr("apply to joint mode only")));
}

TEST(JointStateEePoseTest, ClutchAddsRobotEePosInput) {
  JointStateRetargeter node("leader", JointStateRetargeterMode::kEePose, MiniConfig(/*clutch=*/true));
  ASSERT_EQ(node.inputs().size(), 2u);
  EXPECT_EQ(node.inputs()[1].name, "robot_ee_pos");
  EXPECT_TRUE(node.inputs()[1].optional);
}

TEST(JointStateEePoseTest, EngageLatchesRobotEeHomeWithoutAJump) {
  EeGraph graph(MiniConfig(/*clutch=*/true));
  const Pose pose =
      graph.Run({0.5, -0.3, 0.0}, Context(ExecutionState::kRunning, /*reset=*/true), {0.31, -0.12, 0.44});
  ExpectPosition(pose, 0.31, -0.12, 0.44, kUpstreamTol);
  const std::array<double, 4> quat{0.036972, -0.144792, 0.244626, 0.958033};  // absolute FK orientation
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(pose[3 + i], quat[i], kUpstreamTol);
  EXPECT_TRUE(graph.node().clutch_engaged());
}

TEST(JointStateEePoseTest, NotRunningDoesNotLatch) {
  EeGraph graph(MiniConfig(/*clutch=*/true));
  const Pose pose = graph.Run({0.5, 0.0, 0.0}, Context(ExecutionState::kStopped));
  ExpectPosition(pose, 0.0, 0.0, 0.0, 1e-9);
  EXPECT_FALSE(graph.node().clutch_engaged());
}

TEST(JointStateEePoseTest, MotionAfterEngageAddsTheFkDelta) {
  EeGraph graph(MiniConfig(/*clutch=*/true));
  ExpectPosition(graph.Run({0.2, -0.1, 0.0}, Context(), {0.3, 0.1, 0.5}), 0.3, 0.1, 0.5, kUpstreamTol);
  ExpectPosition(graph.Run({0.8, 0.3, 0.0}), 0.243328, 0.203737, 0.5, kUpstreamTol);
}

TEST(JointStateEePoseTest, ClutchWithoutRobotEeIsPlainFkWhileRunning) {
  EeGraph clutched(MiniConfig(/*clutch=*/true));
  EeGraph plain(MiniConfig());
  for (double j1 : {0.1, 0.4, -0.7}) {
    const Pose a = clutched.Run({j1, 0.2, 0.0});
    const Pose b = plain.Run({j1, 0.2, 0.0});
    for (std::size_t i = 0; i < 7; ++i) EXPECT_NEAR(a[i], b[i], kPoseTol);
  }
}

// Deviation: upstream emits [0,0,0, 0,0,0,1] on every non-RUNNING frame with clutch on, which an IK downstream
// would chase to the base. teleopbench holds the last engaged pose and re-latches on the next RUNNING frame.
TEST(JointStateEePoseTest, LeavingRunningHoldsTheLastEngagedPoseAndReLatches) {
  EeGraph graph(MiniConfig(/*clutch=*/true));
  graph.Run({0.2, -0.1, 0.0}, Context(), {0.3, 0.1, 0.5});
  const Pose engaged = graph.Run({0.8, 0.3, 0.0});
  const Pose paused = graph.Run({1.2, 0.3, 0.0}, Context(ExecutionState::kPaused));
  for (std::size_t i = 0; i < 7; ++i) EXPECT_NEAR(paused[i], engaged[i], 0.0) << i;
  EXPECT_FALSE(graph.node().clutch_engaged());
  // Re-engaging at another leader pose does not jump: it latches where the output was held... (home = robot_ee).
  ExpectPosition(graph.Run({1.2, 0.3, 0.0}, Context(), {0.25, 0.2, 0.5}), 0.25, 0.2, 0.5, kUpstreamTol);
  // A reset goes back to upstream's identity seed.
  ExpectPosition(graph.Run({}, Context(ExecutionState::kStopped, /*reset=*/true)), 0.0, 0.0, 0.0, 0.0);
}

TEST(JointStateEePoseTest, DroppedFrameWhileRunningHoldsWithoutReArming) {
  EeGraph graph(MiniConfig(/*clutch=*/true));
  graph.Run({0.2, -0.1, 0.0}, Context(), {0.3, 0.1, 0.5});
  const Pose before = graph.Run({0.8, 0.3, 0.0});
  const Pose dropped = graph.Run({});
  for (std::size_t i = 0; i < 7; ++i) EXPECT_EQ(dropped[i], before[i]);
  EXPECT_TRUE(graph.node().clutch_engaged());
}

TEST(JointStateEePoseTest, EePipelineActionWidth) {
  GraphBuilder builder;
  NodeHandle retargeter = builder.Add<JointStateRetargeter>("leader", JointStateRetargeterMode::kEePose, MiniConfig());
  const std::vector<std::string> ee = {"pos_x", "pos_y", "pos_z", "quat_x", "quat_y", "quat_z", "quat_w"};
  std::vector<std::string> order = ee;
  order.push_back("gripper_value");
  NodeHandle reorderer = builder.Add<TensorReorderer>(
      "action_reorderer",
      TensorReordererConfig{.inputs = {{"ee_pose", ee, TensorReordererInputType::kArray},
                                       {"gripper_command", {"gripper_value"}, TensorReordererInputType::kScalar}},
                            .output_order = order});
  reorderer.Connect({{"ee_pose", retargeter.Output("ee_pose")}, {"gripper_command", retargeter.Output("gripper_command")}});
  Graph graph = std::move(builder).Build(OutputCombiner({{"action", reorderer.Output("output")}}));
  GroupBuffer& joints = graph.leaf_input(graph.FindLeafInput("leader", "joints"));
  joints.set_float(0, 0.2);
  joints.set_float(1, -0.3);
  joints.set_float(2, 0.5);
  graph.Compute(Context());
  std::span<const float> action = graph.output("action").array<float>(0);
  const std::array<double, 8> expected{0.196013, 0.039734, 0.1, 0.014919, -0.148692, 0.098712, 0.983831, 0.5};
  ASSERT_EQ(action.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_NEAR(action[i], expected[i], kUpstreamTol) << i;
}

}  // namespace
}  // namespace tb::retarget
