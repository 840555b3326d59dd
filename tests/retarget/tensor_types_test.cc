#include "retarget/graph/tensor_types.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"
#include "retarget/core/joint_state.h"
#include "retarget/graph/group_buffer.h"

namespace tb::retarget {
namespace {

using testing::HasSubstr;
using testing::ThrowsMessage;

constexpr std::size_t kSlotAlignment = 8;  // GroupType promises 8-byte aligned slot offsets

PortSpec Port(std::string name, GroupType type, bool optional = false) {
  return PortSpec{std::move(name), std::move(type), optional};
}

// One slot of every storage kind, sized so that an unaligned or overlapping layout would show: odd byte counts
// (uint8[3], float32[5]) sit between 8-byte scalars.
GroupType MixedGroup() {
  return GroupType("mixed", {
                                SlotType::Array("flags", DType::kUInt8, {3}),
                                SlotType::Float("gain"),
                                SlotType::Array("weights", DType::kFloat32, {5}),
                                SlotType::Int("count"),
                                SlotType::Bool("enabled"),
                                SlotType::Array("pose", DType::kFloat64, {2}),
                                SlotType::Array("ids", DType::kInt32, {3}),
                                SlotType::Array("stamps", DType::kInt64, {2}),
                                SlotType::JointStateFrame("leader"),
                                SlotType::JointStateFrame("follower"),
                            });
}
// Slot indices of MixedGroup().
constexpr std::size_t kFlags = 0;
constexpr std::size_t kGain = 1;
constexpr std::size_t kWeights = 2;
constexpr std::size_t kCount = 3;
constexpr std::size_t kEnabled = 4;
constexpr std::size_t kPose = 5;
constexpr std::size_t kIds = 6;
constexpr std::size_t kStamps = 7;
constexpr std::size_t kLeader = 8;
constexpr std::size_t kFollower = 9;

// ---------------------------------------------------------------------------------------------------------------
// DType

TEST(DTypeTest, NamesAndSizes) {
  EXPECT_EQ(DTypeName(DType::kFloat32), "float32");
  EXPECT_EQ(DTypeName(DType::kFloat64), "float64");
  EXPECT_EQ(DTypeName(DType::kInt32), "int32");
  EXPECT_EQ(DTypeName(DType::kInt64), "int64");
  EXPECT_EQ(DTypeName(DType::kUInt8), "uint8");
  EXPECT_EQ(DTypeSize(DType::kFloat32), sizeof(float));
  EXPECT_EQ(DTypeSize(DType::kFloat64), sizeof(double));
  EXPECT_EQ(DTypeSize(DType::kInt32), sizeof(std::int32_t));
  EXPECT_EQ(DTypeSize(DType::kInt64), sizeof(std::int64_t));
  EXPECT_EQ(DTypeSize(DType::kUInt8), sizeof(std::uint8_t));
}

TEST(DTypeTest, VisitDTypeGivesTheElementType) {
  // Each DType's C++ type, told apart by the visitor's type and checked against its numpy name.
  const auto name_of = []<class T>(std::type_identity<T>) -> std::string_view {
    if constexpr (std::is_same_v<T, float>) return "float32";
    if constexpr (std::is_same_v<T, double>) return "float64";
    if constexpr (std::is_same_v<T, std::int32_t>) return "int32";
    if constexpr (std::is_same_v<T, std::int64_t>) return "int64";
    if constexpr (std::is_same_v<T, std::uint8_t>) return "uint8";
    return "another type";
  };
  for (DType dtype : {DType::kFloat32, DType::kFloat64, DType::kInt32, DType::kInt64, DType::kUInt8}) {
    EXPECT_EQ(VisitDType(dtype, name_of), DTypeName(dtype));
  }
  // A visitor that returns nothing.
  std::size_t visited_bytes = 0;
  VisitDType(DType::kInt64, [&]<class T>(std::type_identity<T>) { visited_bytes = sizeof(T); });
  EXPECT_EQ(visited_bytes, 8u);
}

TEST(DTypeTest, ParseDTypeAcceptsEveryName) {
  for (DType dtype : {DType::kFloat32, DType::kFloat64, DType::kInt32, DType::kInt64, DType::kUInt8}) {
    EXPECT_EQ(ParseDType(DTypeName(dtype)), dtype) << DTypeName(dtype);
  }
}

TEST(DTypeTest, ParseDTypeUnknownListsTheValidDTypes) {
  // numpy's "bool" is deliberately not a dtype here: upstream cannot carry bool arrays either.
  EXPECT_THAT([] { ParseDType("bool"); },
              ThrowsMessage<tb::Error>(HasSubstr("unknown dtype 'bool'; expected one of "
                                                 "[float32, float64, int32, int64, uint8]")));
  EXPECT_THAT([] { ParseDType("Float32"); }, ThrowsMessage<tb::Error>(HasSubstr("'Float32'")));
}

// ---------------------------------------------------------------------------------------------------------------
// SlotType

TEST(SlotTypeTest, ScalarKinds) {
  const SlotType f = SlotType::Float("gain");
  const SlotType i = SlotType::Int("count");
  const SlotType b = SlotType::Bool("enabled");
  EXPECT_EQ(f.kind(), SlotKind::kFloat);
  EXPECT_EQ(i.kind(), SlotKind::kInt);
  EXPECT_EQ(b.kind(), SlotKind::kBool);
  for (const SlotType& slot : {f, i, b}) {
    EXPECT_TRUE(slot.is_scalar()) << slot.name();
    EXPECT_EQ(slot.num_elements(), 1) << slot.name();
  }
  EXPECT_EQ(f.name(), "gain");
  EXPECT_EQ(f.DescribeType(), "float");
  EXPECT_EQ(i.DescribeType(), "int");
  EXPECT_EQ(b.DescribeType(), "bool");
}

TEST(SlotTypeTest, ArraysAndJointStatesAreNotScalar) {
  EXPECT_FALSE(SlotType::Array("a", DType::kFloat32, {3}).is_scalar());
  const SlotType frame = SlotType::JointStateFrame("leader");
  EXPECT_EQ(frame.kind(), SlotKind::kJointStateFrame);
  EXPECT_FALSE(frame.is_scalar());
  EXPECT_EQ(frame.DescribeType(), "joint_state_frame");
}

TEST(SlotTypeTest, DescribeTypeOfArrays) {
  EXPECT_EQ(SlotType::Array("positions", DType::kFloat32, {26, 3}).DescribeType(), "float32[26,3]");
  EXPECT_EQ(SlotType::Array("valid", DType::kUInt8, {26}).DescribeType(), "uint8[26]");
  EXPECT_EQ(SlotType::Array("scalar", DType::kFloat64, {}).DescribeType(), "float64[]");
}

TEST(SlotTypeTest, NumElementsIsTheProductOfTheShape) {
  constexpr std::int64_t kJoints = 26;
  constexpr std::int64_t kQuat = 4;
  const SlotType orientations = SlotType::Array("orientations", DType::kFloat32, {kJoints, kQuat});
  EXPECT_EQ(orientations.num_elements(), kJoints * kQuat);
  EXPECT_EQ(orientations.dtype(), DType::kFloat32);
  EXPECT_THAT(orientations.shape(), testing::ElementsAre(kJoints, kQuat));
  // A 0-d array holds one element; a zero dimension holds none.
  EXPECT_EQ(SlotType::Array("scalar", DType::kFloat64, {}).num_elements(), 1);
  EXPECT_EQ(SlotType::Array("empty", DType::kFloat64, {4, 0}).num_elements(), 0);
}

TEST(SlotTypeTest, NegativeDimensionThrows) {
  EXPECT_THAT([] { SlotType::Array("positions", DType::kFloat32, {26, -3}); },
              ThrowsMessage<tb::Error>(HasSubstr("slot 'positions' has a negative dimension -3")));
}

TEST(SlotTypeTest, CompatibilityIgnoresNames) {
  const SlotType a = SlotType::Array("pose", DType::kFloat32, {7});
  EXPECT_TRUE(a.IsCompatibleWith(SlotType::Array("array_input", DType::kFloat32, {7})));
  EXPECT_TRUE(SlotType::Float("x").IsCompatibleWith(SlotType::Float("y")));
  EXPECT_FALSE(a.IsCompatibleWith(SlotType::Array("pose", DType::kFloat64, {7})));
  EXPECT_FALSE(a.IsCompatibleWith(SlotType::Array("pose", DType::kFloat32, {1, 7})));
  EXPECT_FALSE(SlotType::Float("x").IsCompatibleWith(SlotType::Int("x")));
  EXPECT_FALSE(SlotType::Bool("x").IsCompatibleWith(SlotType::Array("x", DType::kUInt8, {})));
}

// ---------------------------------------------------------------------------------------------------------------
// GroupType

TEST(GroupTypeTest, SlotsKeepTheirOrder) {
  const GroupType group = MixedGroup();
  EXPECT_EQ(group.name(), "mixed");
  EXPECT_FALSE(group.has_named_slots());
  EXPECT_THAT(group.SlotNames(), testing::ElementsAre("flags", "gain", "weights", "count", "enabled", "pose", "ids",
                                                      "stamps", "leader", "follower"));
  EXPECT_EQ(group.slots().size(), group.size());
  EXPECT_EQ(group.slot(kCount).name(), "count");
}

TEST(GroupTypeTest, DuplicateSlotNamesThrow) {
  EXPECT_THAT(
      [] { GroupType("arm", {SlotType::Float("elbow"), SlotType::Int("wrist"), SlotType::Bool("elbow")}); },
      ThrowsMessage<tb::Error>(HasSubstr("group 'arm' has two slots named 'elbow'")));
  EXPECT_THAT([] { GroupType::NamedScalars("joints", {"a", "b", "a"}); },
              ThrowsMessage<tb::Error>(HasSubstr("group 'joints' has two slots named 'a'")));
}

TEST(GroupTypeTest, FindSlotAndSlotIndex) {
  const GroupType group = MixedGroup();
  EXPECT_EQ(group.FindSlot("pose"), kPose);
  EXPECT_EQ(group.FindSlot("nope"), std::nullopt);
  EXPECT_EQ(group.SlotIndex("follower"), kFollower);
}

TEST(GroupTypeTest, SlotIndexOfUnknownSlotListsTheSlots) {
  const GroupType group("pedal", {SlotType::Float("left"), SlotType::Float("right")});
  EXPECT_THAT([&] { group.SlotIndex("rudder"); },
              ThrowsMessage<tb::Error>(HasSubstr("group 'pedal' has no slot 'rudder'; its slots are [left, right]")));
}

TEST(GroupTypeTest, StorageLayoutIsAlignedAndLargeEnough) {
  const GroupType group = MixedGroup();
  std::size_t end_of_data = 0;
  for (std::size_t i = 0; i < group.size(); ++i) {
    const SlotType& slot = group.slot(i);
    if (slot.kind() == SlotKind::kJointStateFrame) continue;  // not in the byte storage
    SCOPED_TRACE(slot.name());
    EXPECT_EQ(group.slot_offset(i) % kSlotAlignment, 0U);
    // Slots are laid out in order without overlap.
    EXPECT_GE(group.slot_offset(i), end_of_data);
    const std::size_t bytes =
        slot.is_scalar() ? kSlotAlignment : static_cast<std::size_t>(slot.num_elements()) * DTypeSize(slot.dtype());
    end_of_data = group.slot_offset(i) + bytes;
  }
  EXPECT_GE(group.storage_bytes(), end_of_data);
}

TEST(GroupTypeTest, JointStateSlotsAreNumberedSeparately) {
  const GroupType group = MixedGroup();
  EXPECT_EQ(group.num_joint_state_slots(), 2U);
  EXPECT_EQ(group.slot_offset(kLeader), 0U);
  EXPECT_EQ(group.slot_offset(kFollower), 1U);
}

TEST(GroupTypeTest, EmptyGroupHasNoStorage) {
  const GroupType group("empty", {});
  EXPECT_EQ(group.size(), 0U);
  EXPECT_EQ(group.storage_bytes(), 0U);
}

TEST(GroupTypeTest, NamedScalarsAreNamedFloats) {
  const GroupType joints = GroupType::NamedScalars("joints", {"shoulder", "elbow"});
  EXPECT_TRUE(joints.has_named_slots());
  ASSERT_EQ(joints.size(), 2U);
  EXPECT_EQ(joints.slot(0).kind(), SlotKind::kFloat);
  EXPECT_EQ(joints.slot(1).name(), "elbow");
  EXPECT_EQ(joints.Describe(), "joints [shoulder, elbow]");
}

TEST(GroupTypeTest, DescribeListsTypesOfPlainGroups) {
  const GroupType group("head", {SlotType::Array("head_position", DType::kFloat32, {3}), SlotType::Bool("ok")});
  EXPECT_THAT(group.Describe(), HasSubstr("head {"));
  EXPECT_THAT(group.Describe(), HasSubstr("float32[3]"));
  EXPECT_THAT(group.Describe(), HasSubstr("bool"));
}

// ---------------------------------------------------------------------------------------------------------------
// CheckCompatibility

TEST(CheckCompatibilityTest, EqualStructureIsAccepted) {
  EXPECT_EQ(CheckCompatibility(Port("in", MixedGroup()), Port("out", MixedGroup())), std::nullopt);
}

TEST(CheckCompatibilityTest, OptionalIntoRequiredIsRejectedAndOtherCombinationsAccepted) {
  const GroupType group("g", {SlotType::Float("x")});
  const std::optional<std::string> error =
      CheckCompatibility(Port("target", group), Port("source", group, /*optional=*/true));
  ASSERT_TRUE(error.has_value());
  EXPECT_THAT(*error, HasSubstr("cannot connect optional output 'source' to required input 'target'"));
  EXPECT_EQ(CheckCompatibility(Port("target", group, true), Port("source", group, true)), std::nullopt);
  EXPECT_EQ(CheckCompatibility(Port("target", group, true), Port("source", group)), std::nullopt);
  EXPECT_EQ(CheckCompatibility(Port("target", group), Port("source", group)), std::nullopt);
}

TEST(CheckCompatibilityTest, SlotCountMismatch) {
  const GroupType two("two", {SlotType::Float("a"), SlotType::Float("b")});
  const GroupType one("one", {SlotType::Float("a")});
  const std::optional<std::string> error = CheckCompatibility(Port("in", two), Port("out", one));
  ASSERT_TRUE(error.has_value());
  EXPECT_THAT(*error, HasSubstr("group size mismatch: expected 2 slots"));
  EXPECT_THAT(*error, HasSubstr("given 1 slots"));
}

TEST(CheckCompatibilityTest, SlotKindMismatchNamesTheSlotAndBothTypes) {
  const GroupType want("want", {SlotType::Float("a"), SlotType::Float("speed")});
  const GroupType have("have", {SlotType::Float("a"), SlotType::Bool("moving")});
  const std::optional<std::string> error = CheckCompatibility(Port("in", want), Port("out", have));
  ASSERT_TRUE(error.has_value());
  EXPECT_THAT(*error, HasSubstr("slot 1 type mismatch"));
  EXPECT_THAT(*error, HasSubstr("expected float 'speed'"));
  EXPECT_THAT(*error, HasSubstr("given bool 'moving'"));
}

TEST(CheckCompatibilityTest, ArrayShapeMismatchIsRejected) {
  const GroupType want("want", {SlotType::Array("p", DType::kFloat32, {26, 3})});
  const GroupType have("have", {SlotType::Array("p", DType::kFloat32, {24, 3})});
  const std::optional<std::string> error = CheckCompatibility(Port("in", want), Port("out", have));
  ASSERT_TRUE(error.has_value());
  EXPECT_THAT(*error, HasSubstr("slot 0 type mismatch"));
  EXPECT_THAT(*error, HasSubstr("float32[26,3]"));
  EXPECT_THAT(*error, HasSubstr("float32[24,3]"));
}

// As upstream ("dtype bits mismatch: expected 32, got 64"): no silent narrowing.
TEST(CheckCompatibilityTest, Float64IntoFloat32IsRejected) {
  const GroupType want("want", {SlotType::Array("p", DType::kFloat32, {3})});
  const GroupType have("have", {SlotType::Array("p", DType::kFloat64, {3})});
  const std::optional<std::string> error = CheckCompatibility(Port("in", want), Port("out", have));
  ASSERT_TRUE(error.has_value());
  EXPECT_THAT(*error, HasSubstr("expected float32[3]"));
  EXPECT_THAT(*error, HasSubstr("given float64[3]"));
}

TEST(CheckCompatibilityTest, NamesAreNotComparedForPlainGroups) {
  const GroupType want("input", {SlotType::Array("array_input", DType::kFloat32, {7})});
  const GroupType have("output", {SlotType::Array("pose", DType::kFloat32, {7})});
  EXPECT_EQ(CheckCompatibility(Port("in", want), Port("out", have)), std::nullopt);
}

TEST(CheckCompatibilityTest, NamedGroupsRequireTheSameNamesInOrder) {
  const PortSpec want = Port("in", GroupType::NamedScalars("joints", {"a", "b"}));
  EXPECT_EQ(CheckCompatibility(want, Port("out", GroupType::NamedScalars("other", {"a", "b"}))), std::nullopt);
  const std::optional<std::string> error =
      CheckCompatibility(want, Port("out", GroupType::NamedScalars("joints", {"b", "a"})));
  ASSERT_TRUE(error.has_value());
  EXPECT_THAT(*error, HasSubstr("names differ: expected [a, b], given [b, a]"));
}

// A fixed-schema output (say, a gripper command) can feed a labelled input, and the reverse.
TEST(CheckCompatibilityTest, NamedAndPlainGroupsAreCheckedStructurallyOnly) {
  const PortSpec named = Port("named", GroupType::NamedScalars("joints", {"a", "b"}));
  const PortSpec plain = Port("plain", GroupType("cmd", {SlotType::Float("x"), SlotType::Float("y")}));
  EXPECT_EQ(CheckCompatibility(named, plain), std::nullopt);
  EXPECT_EQ(CheckCompatibility(plain, named), std::nullopt);
}

// ---------------------------------------------------------------------------------------------------------------
// GroupBuffer

TEST(GroupBufferTest, NewBufferIsAbsentAndZeroed) {
  const GroupType type = MixedGroup();
  GroupBuffer buffer(type);
  EXPECT_FALSE(buffer.present());
  EXPECT_EQ(&buffer.type(), &type);
  buffer.set_present();  // presence alone, so the data can be read; it does not write
  EXPECT_EQ(buffer.float_at(kGain), 0.0);
  EXPECT_EQ(buffer.int_at(kCount), 0);
  EXPECT_FALSE(buffer.bool_at(kEnabled));
  EXPECT_THAT(buffer.array<std::uint8_t>(kFlags), testing::Each(0));
  EXPECT_THAT(buffer.array<float>(kWeights), testing::Each(0.0F));
  EXPECT_THAT(buffer.array<double>(kPose), testing::Each(0.0));
  EXPECT_THAT(buffer.array<std::int32_t>(kIds), testing::Each(0));
  EXPECT_THAT(buffer.array<std::int64_t>(kStamps), testing::Each(0));
  EXPECT_TRUE(buffer.joint_state(kLeader).joints.empty());
}

TEST(GroupBufferTest, EveryWriterMakesTheBufferPresent) {
  const GroupType type = MixedGroup();
  GroupBuffer buffer(type);
  const std::vector<std::pair<std::string, void (*)(GroupBuffer&)>> writers = {
      {"set_float", [](GroupBuffer& b) { b.set_float(kGain, 1.0); }},
      {"set_int", [](GroupBuffer& b) { b.set_int(kCount, 1); }},
      {"set_bool", [](GroupBuffer& b) { b.set_bool(kEnabled, true); }},
      {"mutable_array", [](GroupBuffer& b) { b.mutable_array<float>(kWeights)[0] = 1.0F; }},
      {"set_array_element_from_double", [](GroupBuffer& b) { b.set_array_element_from_double(kPose, 0, 1.0); }},
      {"mutable_joint_state", [](GroupBuffer& b) { b.mutable_joint_state(kLeader).device_id = "x"; }},
  };
  for (const auto& [name, write] : writers) {
    buffer.set_absent();
    write(buffer);
    EXPECT_TRUE(buffer.present()) << name;
  }
}

TEST(GroupBufferTest, ScalarsRoundTripWithoutDisturbingNeighbours) {
  constexpr double kGainValue = -2.5;
  constexpr std::int64_t kCountValue = -(std::int64_t{1} << 40);
  const GroupType type = MixedGroup();
  GroupBuffer buffer(type);
  buffer.set_float(kGain, kGainValue);
  buffer.set_int(kCount, kCountValue);
  buffer.set_bool(kEnabled, true);
  EXPECT_EQ(buffer.float_at(kGain), kGainValue);
  EXPECT_EQ(buffer.int_at(kCount), kCountValue);
  EXPECT_TRUE(buffer.bool_at(kEnabled));
  EXPECT_THAT(buffer.array<float>(kWeights), testing::Each(0.0F));
  EXPECT_THAT(buffer.array<double>(kPose), testing::Each(0.0));
  buffer.set_bool(kEnabled, false);
  EXPECT_FALSE(buffer.bool_at(kEnabled));
}

TEST(GroupBufferTest, SetAbsentKeepsTheData) {
  constexpr double kGainValue = 0.75;
  const GroupType type = MixedGroup();
  GroupBuffer buffer(type);
  buffer.set_float(kGain, kGainValue);
  buffer.set_absent();
  EXPECT_FALSE(buffer.present());
  buffer.set_present();
  EXPECT_EQ(buffer.float_at(kGain), kGainValue);
}

TEST(GroupBufferTest, ArraySpansOfEveryDType) {
  const GroupType type = MixedGroup();
  GroupBuffer buffer(type);
  const std::vector<std::uint8_t> flags = {1, 0, 255};
  const std::vector<float> weights = {0.5F, -1.5F, 2.0F, 3.25F, -0.125F};
  const std::vector<double> pose = {1e-9, -7.0};
  const std::vector<std::int32_t> ids = {-1, 0, 2147483647};
  const std::vector<std::int64_t> stamps = {std::int64_t{1} << 50, -3};

  ASSERT_EQ(buffer.mutable_array<std::uint8_t>(kFlags).size(), flags.size());
  ASSERT_EQ(buffer.mutable_array<float>(kWeights).size(), weights.size());
  ASSERT_EQ(buffer.mutable_array<double>(kPose).size(), pose.size());
  ASSERT_EQ(buffer.mutable_array<std::int32_t>(kIds).size(), ids.size());
  ASSERT_EQ(buffer.mutable_array<std::int64_t>(kStamps).size(), stamps.size());
  std::ranges::copy(flags, buffer.mutable_array<std::uint8_t>(kFlags).begin());
  std::ranges::copy(weights, buffer.mutable_array<float>(kWeights).begin());
  std::ranges::copy(pose, buffer.mutable_array<double>(kPose).begin());
  std::ranges::copy(ids, buffer.mutable_array<std::int32_t>(kIds).begin());
  std::ranges::copy(stamps, buffer.mutable_array<std::int64_t>(kStamps).begin());

  const GroupBuffer& view = buffer;
  EXPECT_THAT(view.array<std::uint8_t>(kFlags), testing::ElementsAreArray(flags));
  EXPECT_THAT(view.array<float>(kWeights), testing::ElementsAreArray(weights));
  EXPECT_THAT(view.array<double>(kPose), testing::ElementsAreArray(pose));
  EXPECT_THAT(view.array<std::int32_t>(kIds), testing::ElementsAreArray(ids));
  EXPECT_THAT(view.array<std::int64_t>(kStamps), testing::ElementsAreArray(stamps));
  // Writing the arrays left the scalars alone.
  EXPECT_EQ(view.float_at(kGain), 0.0);
  EXPECT_EQ(view.int_at(kCount), 0);
}

TEST(GroupBufferTest, ArrayElementsRoundTripThroughDoubleForEveryDType) {
  const GroupType type = MixedGroup();
  GroupBuffer buffer(type);
  // Values each dtype represents exactly, so the round trip is lossless.
  const std::vector<std::pair<std::size_t, double>> cases = {
      {kFlags, 200.0}, {kWeights, -0.25}, {kPose, 1.0 / 3.0}, {kIds, -123456.0}, {kStamps, 1099511627776.0},
  };
  for (const auto& [slot, value] : cases) {
    SCOPED_TRACE(type.slot(slot).name());
    const std::size_t last = static_cast<std::size_t>(type.slot(slot).num_elements()) - 1;
    buffer.set_array_element_from_double(slot, last, value);
    EXPECT_EQ(buffer.array_element_as_double(slot, last), value);
    EXPECT_EQ(buffer.array_element_as_double(slot, 0), 0.0);
  }
  // The conversions store the native type.
  EXPECT_EQ(buffer.array<std::uint8_t>(kFlags)[2], 200);
  EXPECT_EQ(buffer.array<float>(kWeights)[4], -0.25F);
  EXPECT_EQ(buffer.array<std::int32_t>(kIds)[2], -123456);
  EXPECT_EQ(buffer.array<std::int64_t>(kStamps)[1], std::int64_t{1} << 40);
}

TEST(GroupBufferTest, CopyFromCopiesPresenceAndData) {
  constexpr double kGainValue = 4.0;
  const GroupType type = MixedGroup();
  GroupBuffer source(type);
  source.set_float(kGain, kGainValue);
  source.mutable_array<float>(kWeights)[1] = 9.0F;
  source.mutable_joint_state(kFollower).joints.push_back(JointSample{.name = "elbow", .position = 0.5});

  GroupBuffer copy(type);
  copy.CopyFrom(source);
  EXPECT_TRUE(copy.present());
  EXPECT_EQ(copy.float_at(kGain), kGainValue);
  EXPECT_EQ(copy.array<float>(kWeights)[1], 9.0F);
  ASSERT_EQ(copy.joint_state(kFollower).joints.size(), 1U);
  EXPECT_EQ(copy.joint_state(kFollower).joints[0].name, "elbow");
  EXPECT_EQ(copy.joint_state(kFollower).joints[0].position, 0.5);

  // A deep copy: changing the source afterwards leaves the copy alone.
  source.set_float(kGain, -1.0);
  source.mutable_joint_state(kFollower).joints.clear();
  EXPECT_EQ(copy.float_at(kGain), kGainValue);
  EXPECT_EQ(copy.joint_state(kFollower).joints.size(), 1U);
}

TEST(GroupBufferTest, CopyFromAnAbsentSourceMakesTheCopyAbsent) {
  const GroupType type = MixedGroup();
  GroupBuffer source(type);
  GroupBuffer copy(type);
  copy.set_float(kGain, 1.0);
  copy.CopyFrom(source);
  EXPECT_FALSE(copy.present());
}

TEST(GroupBufferTest, CopyFromAcceptsACompatibleTypeWithOtherNames) {
  const GroupType source_type("out", {SlotType::Array("pose", DType::kFloat32, {7})});
  const GroupType copy_type("in", {SlotType::Array("array_input", DType::kFloat32, {7})});
  GroupBuffer source(source_type);
  source.mutable_array<float>(0)[6] = 1.0F;
  GroupBuffer copy(copy_type);
  copy.CopyFrom(source);
  EXPECT_EQ(copy.array<float>(0)[6], 1.0F);
}

TEST(GroupBufferTest, JointStateSlotHoldsAFrame) {
  constexpr std::int64_t kSampleTimeNs = 123'456'789;
  const GroupType type = MixedGroup();
  GroupBuffer buffer(type);
  JointStateFrame& frame = buffer.mutable_joint_state(kLeader);
  frame.device_id = "so101_leader";
  frame.sample_time_ns = kSampleTimeNs;
  frame.joints.push_back(JointSample{.name = "shoulder_pan", .position = 0.1});
  frame.joints.push_back(JointSample{.name = "gripper", .position = 0.2, .valid = false});
  EXPECT_TRUE(buffer.present());

  const GroupBuffer& view = buffer;
  EXPECT_EQ(view.joint_state(kLeader).device_id, "so101_leader");
  EXPECT_EQ(view.joint_state(kLeader).sample_time_ns, kSampleTimeNs);
  ASSERT_NE(view.joint_state(kLeader).Find("gripper"), nullptr);
  EXPECT_FALSE(view.joint_state(kLeader).Find("gripper")->valid);
  // The two joint-state slots are separate frames.
  EXPECT_TRUE(view.joint_state(kFollower).joints.empty());
  EXPECT_TRUE(view.joint_state(kFollower).device_id.empty());
}

TEST(GroupBufferTest, MovedBufferKeepsItsData) {
  const GroupType type = MixedGroup();
  GroupBuffer buffer(type);
  buffer.set_int(kCount, 7);
  GroupBuffer moved(std::move(buffer));
  EXPECT_TRUE(moved.present());
  EXPECT_EQ(moved.int_at(kCount), 7);
}

}  // namespace
}  // namespace tb::retarget
