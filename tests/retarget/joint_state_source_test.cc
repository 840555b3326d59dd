// JointStateSource: upstream's test_joint_state_source.py scenarios
// (NVIDIA/IsaacTeleop@eb2cbd57:src/core/retargeting_engine_tests/python/), with teleopbench's decision for missing and
// invalid joints (the group goes absent so downstream holds).

#include "retarget/nodes/joint_state_source.h"

#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"
#include "retarget/graph/graph.h"
#include "tests/retarget/joint_state_test_util.h"

namespace tb::retarget {
namespace {

using ::testing::ElementsAreArray;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using testing::FillFrame;
using testing::kSo101Joints;

constexpr double kExact = 0.0;  // positions pass through untouched

// A graph of just the source, its "joints" output exposed.
class SourceGraph {
 public:
  explicit SourceGraph(std::vector<std::string> joint_names) {
    GraphBuilder builder;
    NodeHandle handle = builder.Add<JointStateSource>("leader", JointStateSourceConfig{"so101_leader", joint_names});
    source_ = &static_cast<const JointStateSource&>(handle.node());
    graph_ = std::make_unique<Graph>(
        std::move(builder).Build(OutputCombiner({{"joints", handle.Output(JointStateSource::kJointsOutput)}})));
    device_ = graph_->FindLeafInput("leader", JointStateSource::kDeviceInput);
  }
  /// Runs a frame; nullptr means "no frame from the device".
  const GroupBuffer& Run(const JointStateFrame* frame) {
    if (frame != nullptr) graph_->leaf_input(device_).mutable_joint_state(0) = *frame;
    graph_->Compute({});
    return graph_->output("joints");
  }
  const JointStateSource& source() const { return *source_; }

 private:
  std::unique_ptr<Graph> graph_;
  LeafInputId device_;
  const JointStateSource* source_;
};

std::vector<double> Values(const GroupBuffer& group) {
  std::vector<double> values;
  for (std::size_t i = 0; i < group.type().size(); ++i) values.push_back(group.float_at(i));
  return values;
}

TEST(JointStateSourceTest, Specs) {
  JointStateSource source("leader", {"so101_leader", kSo101Joints});
  EXPECT_EQ(source.name(), "leader");
  ASSERT_EQ(source.inputs().size(), 1u);
  EXPECT_EQ(source.inputs()[0].name, "deviceio_joint_state");
  ASSERT_EQ(source.outputs().size(), 1u);
  EXPECT_EQ(source.outputs()[0].name, "joints");
  EXPECT_TRUE(source.outputs()[0].optional);
  EXPECT_TRUE(source.outputs()[0].type.has_named_slots());
  EXPECT_EQ(source.outputs()[0].type.SlotNames(), kSo101Joints);
}

TEST(JointStateSourceTest, ActiveFrameEmitsConfiguredJointsInOrder) {
  SourceGraph graph(kSo101Joints);
  JointStateFrame frame;
  std::vector<std::pair<std::string, double>> joints;
  std::vector<double> expected;
  for (std::size_t i = 0; i < kSo101Joints.size(); ++i) {
    expected.push_back(std::round(0.1 * static_cast<double>(i + 1) * 1000.0) / 1000.0);
    joints.emplace_back(kSo101Joints[i], expected.back());
  }
  FillFrame(frame, joints);
  const GroupBuffer& out = graph.Run(&frame);
  ASSERT_TRUE(out.present());
  EXPECT_THAT(Values(out), ElementsAreArray(expected));
  EXPECT_EQ(graph.source().last_status(), JointStateSource::Status::kOk);
}

TEST(JointStateSourceTest, WireOrderDoesNotMatter) {
  SourceGraph graph({"a", "b", "c"});
  JointStateFrame frame;
  FillFrame(frame, {{"c", 3.0}, {"a", 1.0}, {"b", 2.0}, {"extra", 9.0}});
  EXPECT_THAT(Values(graph.Run(&frame)), ElementsAreArray({1.0, 2.0, 3.0}));
}

TEST(JointStateSourceTest, DuplicateWireNameLastOneWins) {
  SourceGraph graph({"a"});
  JointStateFrame frame;
  FillFrame(frame, {{"a", 1.0}, {"a", 2.0}});
  EXPECT_NEAR(graph.Run(&frame).float_at(0), 2.0, kExact);
}

TEST(JointStateSourceTest, NoFrameGivesAbsentJoints) {
  SourceGraph graph(kSo101Joints);
  EXPECT_FALSE(graph.Run(nullptr).present());
  EXPECT_EQ(graph.source().last_status(), JointStateSource::Status::kNoFrame);
}

// Upstream turns a missing joint into 0.0 (test_joint_state_source.py's missing-joint case); teleopbench makes the
// whole group absent instead.
TEST(JointStateSourceTest, MissingJointMakesTheGroupAbsentNotZero) {
  SourceGraph graph({"a", "missing"});
  JointStateFrame frame;
  FillFrame(frame, {{"a", 1.5}});
  EXPECT_FALSE(graph.Run(&frame).present());
  EXPECT_EQ(graph.source().last_status(), JointStateSource::Status::kMissingJoint);
  EXPECT_EQ(graph.source().last_bad_joint(), "missing");
  EXPECT_EQ(graph.source().missing_joint_frames(), 1);
}

TEST(JointStateSourceTest, InvalidOrNonFiniteJointMakesTheGroupAbsent) {
  SourceGraph graph({"a", "b"});
  JointStateFrame frame;
  FillFrame(frame, {{"a", 1.0}, {"b", 2.0}});
  frame.joints[1].valid = false;
  EXPECT_FALSE(graph.Run(&frame).present());
  EXPECT_EQ(graph.source().last_status(), JointStateSource::Status::kInvalidJoint);
  EXPECT_EQ(graph.source().last_bad_joint(), "b");

  frame.joints[1].valid = true;
  frame.joints[0].position = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(graph.Run(&frame).present());
  EXPECT_EQ(graph.source().last_bad_joint(), "a");
  EXPECT_EQ(graph.source().invalid_joint_frames(), 2);

  frame.joints[0].position = 0.5;  // recovers on the next good frame
  EXPECT_THAT(Values(graph.Run(&frame)), ElementsAreArray({0.5, 2.0}));
}

TEST(JointStateSourceTest, ConfigErrors) {
  EXPECT_THAT([] { JointStateSource("leader", {"dev", {}}); },
              ThrowsMessage<Error>(HasSubstr("node 'leader': joint_names is empty")));
  EXPECT_THAT([] { JointStateSource("leader", {"dev", {"a", "b", "a"}}); },
              ThrowsMessage<Error>(HasSubstr("joint 'a' is listed twice in joint_names")));
  // Bounded: a hostile pipeline listing 200k names is refused at once (the duplicate check is linear anyway).
  std::vector<std::string> many;
  for (int i = 0; i < 200'000; ++i) many.push_back("j" + std::to_string(i));
  EXPECT_THAT([&] { JointStateSource("leader", {"dev", many}); },
              ThrowsMessage<Error>(HasSubstr("joint_names lists 200000 joints; a frame holds at most 1024")));
}

}  // namespace
}  // namespace tb::retarget
