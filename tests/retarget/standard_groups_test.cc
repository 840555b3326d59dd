#include "retarget/graph/standard_groups.h"

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/graph/tensor_types.h"

namespace tb::retarget {
namespace {

using testing::HasSubstr;

constexpr std::int64_t kHandJoints = 26;
constexpr std::int64_t kBodyJoints = 24;
constexpr std::size_t kNumControllerSlots = 14;
constexpr std::size_t kSqueezeSlot = 12;
constexpr std::size_t kTriggerSlot = 13;

// What one slot of a standard group must be. The dtype is only meaningful for arrays.
struct ExpectedSlot {
  std::string name;
  SlotKind kind;
  DType dtype = DType::kFloat32;
  std::vector<std::int64_t> shape = {};
};

ExpectedSlot FloatSlot(std::string name) { return {std::move(name), SlotKind::kFloat}; }
ExpectedSlot BoolSlot(std::string name) { return {std::move(name), SlotKind::kBool}; }
ExpectedSlot ArraySlot(std::string name, DType dtype, std::vector<std::int64_t> shape) {
  return {std::move(name), SlotKind::kArray, dtype, std::move(shape)};
}

// Checks names, order, kinds, dtypes and shapes, reporting every slot that differs.
void ExpectSlots(const GroupType& group, const std::vector<ExpectedSlot>& expected) {
  ASSERT_EQ(group.size(), expected.size()) << group.Describe();
  for (std::size_t i = 0; i < expected.size(); ++i) {
    SCOPED_TRACE(testing::Message() << group.name() << " slot " << i);
    const SlotType& slot = group.slot(i);
    EXPECT_EQ(slot.name(), expected[i].name);
    EXPECT_EQ(slot.kind(), expected[i].kind);
    if (expected[i].kind == SlotKind::kArray) {
      EXPECT_EQ(slot.dtype(), expected[i].dtype) << DTypeName(slot.dtype());
      EXPECT_EQ(slot.shape(), expected[i].shape);
    }
  }
}

PortSpec Port(std::string name, GroupType type, bool optional = false) {
  return PortSpec{std::move(name), std::move(type), optional};
}

TEST(StandardGroupsTest, HandInputSlots) {
  const GroupType hand = HandInput();
  EXPECT_EQ(hand.name(), "hand");
  ExpectSlots(hand, {
                        ArraySlot("hand_joint_positions", DType::kFloat32, {kHandJoints, 3}),
                        ArraySlot("hand_joint_orientations", DType::kFloat32, {kHandJoints, 4}),
                        ArraySlot("hand_joint_radii", DType::kFloat32, {kHandJoints}),
                        // uint8, not bool: upstream rejects bool arrays.
                        ArraySlot("hand_joint_valid", DType::kUInt8, {kHandJoints}),
                    });
}

TEST(StandardGroupsTest, HeadInputSlots) {
  const GroupType head = HeadInput();
  EXPECT_EQ(head.name(), "head");
  ExpectSlots(head, {
                        ArraySlot("head_position", DType::kFloat32, {3}),
                        ArraySlot("head_orientation", DType::kFloat32, {4}),
                        BoolSlot("head_is_valid"),
                        BoolSlot("head_is_tracked"),
                    });
}

TEST(StandardGroupsTest, ControllerInputSlots) {
  const GroupType controller = ControllerInput();
  EXPECT_EQ(controller.name(), "controller");
  ExpectSlots(controller, {
                              ArraySlot("controller_grip_position", DType::kFloat32, {3}),
                              ArraySlot("controller_grip_orientation", DType::kFloat32, {4}),
                              BoolSlot("controller_grip_is_valid"),
                              ArraySlot("controller_aim_position", DType::kFloat32, {3}),
                              ArraySlot("controller_aim_orientation", DType::kFloat32, {4}),
                              BoolSlot("controller_aim_is_valid"),
                              FloatSlot("controller_primary_click"),
                              FloatSlot("controller_secondary_click"),
                              FloatSlot("controller_thumbstick_x"),
                              FloatSlot("controller_thumbstick_y"),
                              FloatSlot("controller_thumbstick_click"),
                              FloatSlot("controller_menu_click"),
                              FloatSlot("controller_squeeze_value"),
                              FloatSlot("controller_trigger_value"),
                          });
}

// Singled out because it is the easiest to get wrong: upstream puts squeeze before trigger.
TEST(StandardGroupsTest, ControllerSqueezeComesBeforeTrigger) {
  const GroupType controller = ControllerInput();
  ASSERT_EQ(controller.size(), kNumControllerSlots);
  EXPECT_EQ(controller.slot(kSqueezeSlot).name(), "controller_squeeze_value");
  EXPECT_EQ(controller.slot(kTriggerSlot).name(), "controller_trigger_value");
  EXPECT_EQ(kControllerSqueezeValue, kSqueezeSlot);
  EXPECT_EQ(kControllerTriggerValue, kTriggerSlot);
}

TEST(StandardGroupsTest, FullBodyInputSlots) {
  const GroupType body = FullBodyInput();
  EXPECT_EQ(body.name(), "body");
  ExpectSlots(body, {
                        ArraySlot("body_joint_positions", DType::kFloat32, {kBodyJoints, 3}),
                        ArraySlot("body_joint_orientations", DType::kFloat32, {kBodyJoints, 4}),
                        ArraySlot("body_joint_valid", DType::kUInt8, {kBodyJoints}),
                    });
}

TEST(StandardGroupsTest, TransformMatrixSlots) {
  const GroupType transform = TransformMatrix();
  EXPECT_EQ(transform.name(), "transform");
  ExpectSlots(transform, {ArraySlot("transform_matrix", DType::kFloat32, {4, 4})});
}

TEST(StandardGroupsTest, Generic3AxisPedalInputSlots) {
  const GroupType pedal = Generic3AxisPedalInput();
  EXPECT_EQ(pedal.name(), "generic_3axis_pedal");
  ExpectSlots(pedal, {
                         FloatSlot("pedal_left_pedal"),
                         FloatSlot("pedal_right_pedal"),
                         FloatSlot("pedal_rudder"),
                     });
}

TEST(StandardGroupsTest, JointCountConstants) {
  EXPECT_EQ(kNumHandJoints, static_cast<std::size_t>(kHandJoints));
  EXPECT_EQ(kNumBodyJoints, static_cast<std::size_t>(kBodyJoints));
}

// Fixed-schema groups are compared structurally, as upstream; only label lists are named.
TEST(StandardGroupsTest, FixedSchemaGroupsAreNotNamed) {
  for (const GroupType& group :
       {HandInput(), HeadInput(), ControllerInput(), FullBodyInput(), TransformMatrix(), Generic3AxisPedalInput()}) {
    EXPECT_FALSE(group.has_named_slots()) << group.name();
  }
}

TEST(StandardGroupsTest, HandInputIndexMatchesSlotIndex) {
  const GroupType hand = HandInput();
  EXPECT_EQ(kHandJointPositions, hand.SlotIndex("hand_joint_positions"));
  EXPECT_EQ(kHandJointOrientations, hand.SlotIndex("hand_joint_orientations"));
  EXPECT_EQ(kHandJointRadii, hand.SlotIndex("hand_joint_radii"));
  EXPECT_EQ(kHandJointValid, hand.SlotIndex("hand_joint_valid"));
}

TEST(StandardGroupsTest, HeadInputIndexMatchesSlotIndex) {
  const GroupType head = HeadInput();
  EXPECT_EQ(kHeadPosition, head.SlotIndex("head_position"));
  EXPECT_EQ(kHeadOrientation, head.SlotIndex("head_orientation"));
  EXPECT_EQ(kHeadIsValid, head.SlotIndex("head_is_valid"));
  EXPECT_EQ(kHeadIsTracked, head.SlotIndex("head_is_tracked"));
}

TEST(StandardGroupsTest, ControllerInputIndexMatchesSlotIndex) {
  const GroupType controller = ControllerInput();
  EXPECT_EQ(kControllerGripPosition, controller.SlotIndex("controller_grip_position"));
  EXPECT_EQ(kControllerGripOrientation, controller.SlotIndex("controller_grip_orientation"));
  EXPECT_EQ(kControllerGripIsValid, controller.SlotIndex("controller_grip_is_valid"));
  EXPECT_EQ(kControllerAimPosition, controller.SlotIndex("controller_aim_position"));
  EXPECT_EQ(kControllerAimOrientation, controller.SlotIndex("controller_aim_orientation"));
  EXPECT_EQ(kControllerAimIsValid, controller.SlotIndex("controller_aim_is_valid"));
  EXPECT_EQ(kControllerPrimaryClick, controller.SlotIndex("controller_primary_click"));
  EXPECT_EQ(kControllerSecondaryClick, controller.SlotIndex("controller_secondary_click"));
  EXPECT_EQ(kControllerThumbstickX, controller.SlotIndex("controller_thumbstick_x"));
  EXPECT_EQ(kControllerThumbstickY, controller.SlotIndex("controller_thumbstick_y"));
  EXPECT_EQ(kControllerThumbstickClick, controller.SlotIndex("controller_thumbstick_click"));
  EXPECT_EQ(kControllerMenuClick, controller.SlotIndex("controller_menu_click"));
  EXPECT_EQ(kControllerSqueezeValue, controller.SlotIndex("controller_squeeze_value"));
  EXPECT_EQ(kControllerTriggerValue, controller.SlotIndex("controller_trigger_value"));
}

TEST(StandardGroupsTest, FullBodyInputIndexMatchesSlotIndex) {
  const GroupType body = FullBodyInput();
  EXPECT_EQ(kBodyJointPositions, body.SlotIndex("body_joint_positions"));
  EXPECT_EQ(kBodyJointOrientations, body.SlotIndex("body_joint_orientations"));
  EXPECT_EQ(kBodyJointValid, body.SlotIndex("body_joint_valid"));
}

TEST(StandardGroupsTest, Generic3AxisPedalInputIndexMatchesSlotIndex) {
  const GroupType pedal = Generic3AxisPedalInput();
  EXPECT_EQ(kPedalLeftPedal, pedal.SlotIndex("pedal_left_pedal"));
  EXPECT_EQ(kPedalRightPedal, pedal.SlotIndex("pedal_right_pedal"));
  EXPECT_EQ(kPedalRudder, pedal.SlotIndex("pedal_rudder"));
}

TEST(StandardGroupsTest, HandJointFollowsOpenXrOrder) {
  constexpr std::size_t kPalm = 0;
  constexpr std::size_t kWrist = 1;
  constexpr std::size_t kThumbTip = 5;
  constexpr std::size_t kIndexTip = 10;
  constexpr std::size_t kMiddleTip = 15;
  constexpr std::size_t kRingTip = 20;
  constexpr std::size_t kLittleTip = 25;
  EXPECT_EQ(static_cast<std::size_t>(HandJoint::kPalm), kPalm);
  EXPECT_EQ(static_cast<std::size_t>(HandJoint::kWrist), kWrist);
  EXPECT_EQ(static_cast<std::size_t>(HandJoint::kThumbTip), kThumbTip);
  EXPECT_EQ(static_cast<std::size_t>(HandJoint::kIndexTip), kIndexTip);
  EXPECT_EQ(static_cast<std::size_t>(HandJoint::kMiddleTip), kMiddleTip);
  EXPECT_EQ(static_cast<std::size_t>(HandJoint::kRingTip), kRingTip);
  EXPECT_EQ(static_cast<std::size_t>(HandJoint::kLittleTip), kLittleTip);
  // The last enumerator closes the list, so the enum has exactly one value per hand-input row.
  EXPECT_EQ(static_cast<std::size_t>(HandJoint::kLittleTip) + 1, kNumHandJoints);
}

TEST(StandardGroupsTest, StandardGroupByNameFindsEveryGroup) {
  const std::vector<std::pair<std::string, GroupType>> expected = {
      {"HandInput", HandInput()},
      {"HeadInput", HeadInput()},
      {"ControllerInput", ControllerInput()},
      {"FullBodyInput", FullBodyInput()},
      {"TransformMatrix", TransformMatrix()},
      {"Generic3AxisPedalInput", Generic3AxisPedalInput()},
  };
  for (const auto& [name, group] : expected) {
    SCOPED_TRACE(name);
    const std::optional<GroupType> found = StandardGroupByName(name);
    ASSERT_TRUE(found.has_value());
    EXPECT_EQ(found->name(), group.name());
    EXPECT_EQ(found->SlotNames(), group.SlotNames());
    EXPECT_EQ(CheckCompatibility(Port("in", group), Port("out", *found)), std::nullopt);
  }
}

TEST(StandardGroupsTest, StandardGroupByNameUnknownIsNullopt) {
  EXPECT_FALSE(StandardGroupByName("NoSuchGroup").has_value());
  EXPECT_FALSE(StandardGroupByName("").has_value());
  // Lookup is by factory name, in exact case.
  EXPECT_FALSE(StandardGroupByName("handinput").has_value());
}

TEST(StandardGroupsTest, StandardGroupNamesListsEveryLookupName) {
  const std::vector<std::string> names = StandardGroupNames();
  EXPECT_THAT(names, testing::ElementsAre("HandInput", "HeadInput", "ControllerInput", "FullBodyInput",
                                          "TransformMatrix", "Generic3AxisPedalInput"));
  for (const std::string& name : names) EXPECT_TRUE(StandardGroupByName(name).has_value()) << name;
}

TEST(StandardGroupsTest, RobotHandJointsIsANamedFloatGroup) {
  const GroupType joints = RobotHandJoints("hand_joints_right", {"thumb", "index", "middle"});
  EXPECT_EQ(joints.name(), "hand_joints_right");
  EXPECT_TRUE(joints.has_named_slots());
  ExpectSlots(joints, {FloatSlot("thumb"), FloatSlot("index"), FloatSlot("middle")});
}

TEST(StandardGroupsTest, RobotHandJointsRejectsReorderedNames) {
  const PortSpec expected = Port("in", RobotHandJoints("hand_joints", {"thumb", "index", "middle"}));
  const PortSpec given = Port("out", RobotHandJoints("hand_joints", {"index", "thumb", "middle"}));
  const std::optional<std::string> error = CheckCompatibility(expected, given);
  ASSERT_TRUE(error.has_value());
  EXPECT_THAT(*error, HasSubstr("[thumb, index, middle]"));
  EXPECT_THAT(*error, HasSubstr("[index, thumb, middle]"));
}

TEST(StandardGroupsTest, RobotHandJointsAcceptsEqualNames) {
  const std::vector<std::string> names = {"thumb", "index", "middle"};
  // The group names may differ; only the joint labels carry meaning.
  EXPECT_EQ(CheckCompatibility(Port("in", RobotHandJoints("left", names)), Port("out", RobotHandJoints("right", names))),
            std::nullopt);
}

TEST(StandardGroupsTest, ControllerIsCompatibleWithItself) {
  EXPECT_EQ(CheckCompatibility(Port("in", ControllerInput()), Port("out", ControllerInput())), std::nullopt);
}

TEST(StandardGroupsTest, ControllerIsNotCompatibleWithHead) {
  const std::optional<std::string> error = CheckCompatibility(Port("in", ControllerInput()), Port("out", HeadInput()));
  ASSERT_TRUE(error.has_value());
  EXPECT_THAT(*error, HasSubstr("group size mismatch"));
}

TEST(StandardGroupsTest, OptionalOutputIntoRequiredInputIsRejected) {
  const std::optional<std::string> error =
      CheckCompatibility(Port("hand_in", HandInput()), Port("hand_left", HandInput(), /*optional=*/true));
  ASSERT_TRUE(error.has_value());
  EXPECT_THAT(*error, HasSubstr("cannot connect optional output"));
  EXPECT_THAT(*error, HasSubstr("hand_left"));
  EXPECT_THAT(*error, HasSubstr("hand_in"));
}

TEST(StandardGroupsTest, OptionalOrRequiredOutputIntoOptionalInputIsAccepted) {
  const PortSpec optional_input = Port("hand_in", HandInput(), /*optional=*/true);
  EXPECT_EQ(CheckCompatibility(optional_input, Port("hand_left", HandInput(), /*optional=*/true)), std::nullopt);
  EXPECT_EQ(CheckCompatibility(optional_input, Port("hand_left", HandInput())), std::nullopt);
}

}  // namespace
}  // namespace tb::retarget
