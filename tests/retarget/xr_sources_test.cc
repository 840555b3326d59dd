// The XR sources and transforms (retarget/nodes/xr_sources.h): their ports under upstream's names, pass-through
// with absence, the pose transform p' = R p + t, q' = quat(R) q, and Transformed() next to each source
// (upstream's test_sources.py and the Franka stack pipeline of its retargeting-interface docs).

#include "retarget/nodes/xr_sources.h"

#include <cmath>
#include <numbers>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"
#include "retarget/graph/graph.h"
#include "retarget/nodes/se3_retargeters.h"
#include "retarget/nodes/value_input.h"
#include "tests/retarget/xr_test_util.h"

namespace tb::retarget {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using testing::MakeRig;
using testing::Running;
using testing::Rz;

constexpr double kPi = std::numbers::pi;
// Float32 slots: positions of a few metres and unit quaternions round to ~1e-7; 1e-6 is a safe bound.
constexpr double kFloat32Tol = 1e-6;

TEST(XrSourcesTest, PortsCarryUpstreamsNames) {
  EXPECT_THAT(HandsSource("hands").InputNames(), ElementsAre("deviceio_hand_left", "deviceio_hand_right"));
  EXPECT_THAT(HandsSource("hands").OutputNames(), ElementsAre("hand_left", "hand_right"));
  EXPECT_THAT(ControllersSource("c").InputNames(), ElementsAre("deviceio_controller_left", "deviceio_controller_right"));
  EXPECT_THAT(ControllersSource("c").OutputNames(), ElementsAre("controller_left", "controller_right"));
  EXPECT_THAT(HeadSource("h").OutputNames(), ElementsAre("head"));
  EXPECT_THAT(Generic3AxisPedalSource("p").InputNames(), ElementsAre("deviceio_pedals"));
  EXPECT_THAT(Generic3AxisPedalSource("p").OutputNames(), ElementsAre("pedals"));
  EXPECT_EQ(Generic3AxisPedalSource("p").collection_id(), "generic_3axis_pedal");
  EXPECT_THAT(FullBodySource("b").OutputNames(), ElementsAre("full_body"));
  const ControllersSource controllers("c");
  for (const PortSpec& port : controllers.outputs()) {
    EXPECT_TRUE(port.optional);
    EXPECT_EQ(port.type.size(), 14u);
  }
}

TEST(XrSourcesTest, APresentRecordPassesThroughAndAnAbsentOneStaysAbsent) {
  auto rig = MakeRig<ControllersSource>("controllers");
  testing::WriteController(rig.in("deviceio_controller_right"),
                           {.grip_position = {0.1, 0.2, 0.3}, .grip_valid = false, .squeeze = 0.7, .trigger = 0.2});
  rig.Run();
  const GroupBuffer& right = rig.out("controller_right");
  ASSERT_TRUE(right.present());
  EXPECT_FALSE(rig.out("controller_left").present());
  EXPECT_FALSE(right.bool_at(kControllerGripIsValid));  // flags travel with the data
  EXPECT_FLOAT_EQ(right.array<float>(kControllerGripPosition)[1], 0.2f);
  EXPECT_EQ(right.float_at(kControllerSqueezeValue), 0.7);
  EXPECT_EQ(right.float_at(kControllerTriggerValue), 0.2);
  rig.Run();  // nothing fed: both absent
  EXPECT_FALSE(rig.out("controller_right").present());
}

TEST(XrSourcesTest, AnUntrackedHeadIsStillEmitted) {
  auto rig = MakeRig<HeadSource>("head");
  GroupBuffer& head = rig.in("deviceio_head");
  testing::WritePose(head, kHeadPosition, kHeadOrientation, {0, 1.6, 0}, Eigen::Quaterniond::Identity());
  head.set_bool(kHeadIsValid, false);
  head.set_bool(kHeadIsTracked, false);
  rig.Run();
  ASSERT_TRUE(rig.out("head").present());
  EXPECT_FALSE(rig.out("head").bool_at(kHeadIsTracked));
}

TEST(XrSourcesTest, TransformsMovePosesAndCopyTheRest) {
  auto rig = MakeRig<XrTransform>("t", XrTransformKind::kControllers);
  EXPECT_EQ(rig.node().kind(), "ControllerTransform");
  // world_T_anchor: Rz(90 deg), then +1 m in x.
  const Eigen::Matrix3d r = Rz(kPi / 2).toRotationMatrix();
  std::span<float> m = rig.in("transform").mutable_array<float>(0);
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) m[static_cast<std::size_t>(4 * row + col)] = static_cast<float>(r(row, col));
  }
  m[3] = 1.0f;
  m[7] = 0.0f;
  m[11] = 0.0f;
  m[12] = m[13] = m[14] = 0.0f;
  m[15] = 1.0f;
  testing::WriteController(rig.in("controller_left"),
                           {.grip_position = {1, 0, 0}, .aim_position = {0, 2, 0}, .squeeze = 0.4});
  rig.Run();
  const GroupBuffer& left = rig.out("controller_left");
  ASSERT_TRUE(left.present());
  EXPECT_FALSE(rig.out("controller_right").present());
  const std::span<const float> grip = left.array<float>(kControllerGripPosition);
  EXPECT_NEAR(grip[0], 1.0, kFloat32Tol);  // Rz90 (1,0,0) = (0,1,0), + (1,0,0)
  EXPECT_NEAR(grip[1], 1.0, kFloat32Tol);
  const std::span<const float> aim = left.array<float>(kControllerAimPosition);
  EXPECT_NEAR(aim[0], -1.0, kFloat32Tol);  // Rz90 (0,2,0) = (-2,0,0), + (1,0,0)
  EXPECT_NEAR(aim[1], 0.0, kFloat32Tol);
  const std::span<const float> q = left.array<float>(kControllerGripOrientation);
  EXPECT_NEAR(q[2], std::sqrt(0.5), kFloat32Tol);
  EXPECT_NEAR(q[3], std::sqrt(0.5), kFloat32Tol);
  EXPECT_EQ(left.float_at(kControllerSqueezeValue), 0.4);
}

TEST(XrSourcesTest, AHandTransformMovesEveryJointAndKeepsRadiiAndFlags) {
  auto rig = MakeRig<XrTransform>("t", XrTransformKind::kHands);
  std::span<float> m = rig.in("transform").mutable_array<float>(0);
  for (std::size_t i = 0; i < 16; ++i) m[i] = (i % 5 == 0) ? 1.0f : 0.0f;  // identity
  m[11] = 0.5f;                                                            // + 0.5 m in z
  testing::WriteHand(rig.in("hand_right"), /*all_valid=*/true);
  testing::WriteHandJoint(rig.in("hand_right"), HandJoint::kLittleTip, {0.1, 0, 0}, Eigen::Quaterniond::Identity(),
                          /*valid=*/false);
  rig.Run();
  const GroupBuffer& hand = rig.out("hand_right");
  for (std::size_t j = 0; j < kNumHandJoints; ++j) EXPECT_FLOAT_EQ(hand.array<float>(kHandJointPositions)[3 * j + 2], 0.5f);
  EXPECT_FLOAT_EQ(hand.array<float>(kHandJointPositions)[3 * 25], 0.1f);
  EXPECT_EQ(hand.array<std::uint8_t>(kHandJointValid)[25], 0);
  EXPECT_FLOAT_EQ(hand.array<float>(kHandJointRadii)[3], 0.01f);
}

TEST(XrSourcesTest, TransformedAddsTheTransformNextToTheSourceAndItMustBeFed) {
  GraphBuilder builder;
  NodeHandle controllers = builder.Add<ControllersSource>("controllers");
  NodeHandle anchor = builder.Add<ValueInput>("world_T_anchor", TransformMatrix(), /*optional=*/false);
  NodeHandle moved = ControllersSource::Transformed(controllers, anchor.Output(ValueInput::kValue));
  EXPECT_EQ(moved.node().name(), "controllers_transformed");
  EXPECT_EQ(moved.node().kind(), "ControllerTransform");
  Se3RetargeterConfig config;
  config.input_device = "controller_right";
  config.zero_out_xy_rotation = false;
  config.target_offset_roll = 0.0;
  NodeHandle se3 = builder.Add<Se3AbsRetargeter>(config, "ee_pose");
  se3.Connect({{"controller_right", moved.Output(ControllersSource::kRight)}});
  Graph graph = std::move(builder).Build(OutputCombiner({{"action", se3.Output("ee_pose")}}));

  testing::WriteController(graph.leaf_input(graph.FindLeafInput("controllers", "deviceio_controller_right")),
                           {.grip_position = {0.1, 0.2, 0.3}});
  EXPECT_THAT([&] { graph.Compute(Running()); }, ThrowsMessage<Error>(HasSubstr("world_T_anchor")));

  testing::WriteController(graph.leaf_input(graph.FindLeafInput("controllers", "deviceio_controller_right")),
                           {.grip_position = {0.1, 0.2, 0.3}});
  std::span<float> m = graph.leaf_input(graph.FindLeafInput("world_T_anchor", "value")).mutable_array<float>(0);
  for (std::size_t i = 0; i < 16; ++i) m[i] = (i % 5 == 0) ? 1.0f : 0.0f;
  m[3] = -1.0f;  // the anchor 1 m behind the world origin in x
  graph.Compute(Running());
  const std::span<const float> pose = graph.output("action").array<float>(0);
  EXPECT_NEAR(pose[0], -0.9, kFloat32Tol);
  EXPECT_NEAR(pose[1], 0.2, kFloat32Tol);
  EXPECT_NEAR(pose[6], 1.0, kFloat32Tol);
}

}  // namespace
}  // namespace tb::retarget
