// An XR controller drives the SO-101 follower through the clutch (scenes/pipelines/so101_xr_clutch.yaml): the
// synthetic figure eight is tracked in task space, the command holds while the clutch is released and carries on
// without a jump when it engages again, the trigger closes the gripper, and a stream whose leaf the graph lacks is
// refused naming it. The loop feeds world_T_anchor whatever the stream: the Franka stack pipeline, which requires
// it, replays from a recording as it runs live.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"
#include "retarget/graph/standard_groups.h"
#include "retarget/pipeline/pipeline_file.h"
#include "sim/scoring/pose_metrics.h"
#include "sim/loop/closed_loop.h"
#include "sim/loop/xr_stream.h"
#include "sim/mujoco/model.h"
#include "devices/mcap/xr_recorder.h"
#include "devices/replay/xr_trace.h"
#include "retarget/nodes/rotations.h"
#include "tests/support/repo.h"
#include "tests/support/scratch_dir.h"

namespace tb::loop {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using tb::testing::kSo101Scene;
using tb::testing::Repo;

constexpr const char* kClutchPipeline = "scenes/pipelines/so101_xr_clutch.yaml";
constexpr const char* kFrankaPipeline = "scenes/pipelines/franka_stack_xr.yaml";
constexpr double kRunS = 7.0;
constexpr std::int64_t kTickNs = 10'000'000;  // 100 Hz
// The figure eight moves at most 2 pi * 4 cm / 4 s ~ 6.3 cm/s ~ 0.63 mm per 10 ms tick (the x speed dominates); a
// re-engage that jumped would step by the controller's travel while released, several centimetres.
constexpr double kMaxSmoothStepMm = 1.5;
// The follower tracks the slow figure with the IK converged: well under a millimetre on this path.
constexpr double kTrackingP95Mm = 2.0;
// float32 output of a held command, compared after the IK's site pose: bit-identical targets.
constexpr double kHeldTol = 0.0;

struct XrRun {
  sim::Model model;
  retarget::Graph graph;
  FigureEightController stream;
  ClosedLoop loop;
  scoring::RunScores scores;

  XrRun()
      : model(sim::Model::FromFile(Repo(kSo101Scene))),
        graph(pipeline::LoadPipelineFile(Repo(kClutchPipeline))),
        loop(Config(), stream, graph, model) {
    loop.Run();
    scores = loop.ComputeScores();
  }
  static ClosedLoopConfig Config() {
    ClosedLoopConfig config;
    config.duration_s = kRunS;
    config.action_mode = ActionMode::kTask;
    return config;
  }
};

TEST(XrLoopTest, TheClutchHoldsWhileReleasedAndReEngagesWithoutAJump) {
  XrRun run;
  const FigureEightControllerConfig& figure = run.stream.config();
  ASSERT_TRUE(run.scores.ee.has_value());
  EXPECT_LT(run.scores.ee->error.position_mm.p95_abs, kTrackingP95Mm);
  EXPECT_LT(run.scores.ee->target_max_step_mm, kMaxSmoothStepMm);
  EXPECT_EQ(run.loop.stats().ik_not_converged, 0);
  EXPECT_EQ(run.loop.stats().frames_to_graph, run.loop.stats().ticks);

  // Released from 4.5 s to 5.5 s: the command holds exactly while the controller keeps moving.
  const std::span<const Pose> target = run.loop.recorder().ee_target();
  const auto tick_at = [](double t_s) { return static_cast<std::size_t>(std::llround(t_s * 1e9 / kTickNs)); };
  const std::size_t release = tick_at(figure.squeezed[0].second) + 1;
  const std::size_t reengage = tick_at(figure.squeezed[1].first);
  for (std::size_t k = release; k < reengage; ++k) {
    EXPECT_LE(scoring::PositionErrorMm(target[release], target[k]), kHeldTol) << "tick " << k;
  }
  EXPECT_GT((run.stream.GripPosition(figure.squeezed[1].first) - run.stream.GripPosition(figure.squeezed[0].second))
                .norm(),
            0.01);  // the controller did travel while released
  // Engaged: the command moves with the controller, 1:1 (position_scale 1).
  const std::size_t a = tick_at(1.0);
  const std::size_t b = tick_at(1.2);
  const double commanded = scoring::PositionErrorMm(target[a], target[b]);
  const double moved = 1000.0 * (run.stream.GripPosition(1.2) - run.stream.GripPosition(1.0)).norm();
  EXPECT_NEAR(commanded, moved, 0.01);
}

TEST(XrLoopTest, TheTriggerClosesTheGripper) {
  XrRun run;
  const std::vector<std::string>& joints = run.loop.scored_joints();
  const auto gripper = std::find(joints.begin(), joints.end(), "gripper");
  ASSERT_NE(gripper, joints.end());
  const auto column = static_cast<Eigen::Index>(gripper - joints.begin());
  const auto command = run.loop.recorder().command();
  const auto at = [&](double t_s) { return command(static_cast<Eigen::Index>(std::llround(t_s * 100)), column); };
  // Closedness 0 (open) before the pull, 1 (closed) at its middle: the command spans the actuator's range.
  EXPECT_GT(std::abs(at(2.0) - at(1.0)), 1.0);
  EXPECT_NEAR(at(3.0), at(1.0), 1e-9);  // released again
}

TEST(XrLoopTest, RunsAreDeterministic) {
  XrRun first;
  XrRun second;
  EXPECT_EQ(first.loop.recorder().follower(), second.loop.recorder().follower());
}

// The figure eight's right controller at every tick of kRunS, to MCAP in Isaac Teleop's controller layout.
void RecordFigureEight(const std::string& path) {
  FigureEightController live;
  mcap::XrRecorder recorder(path);
  for (std::int64_t t = 0; t <= static_cast<std::int64_t>(kRunS * 1e9); t += kTickNs) {
    recorder.Write(live.Sample(t), devices::Side::kRight);
  }
  recorder.Close();
}

// The figure eight recorded to MCAP in Isaac Teleop's controller layout and replayed: the same run, bit for bit.
TEST(XrLoopTest, ARecordedControllerReplaysAsTheLiveStream) {
  tb::testing::ScratchDir dir;
  const std::string path = (dir.path() / "figure8.mcap").string();
  RecordFigureEight(path);
  XrRun live;
  const sim::Model model = sim::Model::FromFile(Repo(kSo101Scene));
  retarget::Graph graph = pipeline::LoadPipelineFile(Repo(kClutchPipeline));
  XrReplay replay(devices::LoadXrTrace(path), "xr:" + path);
  ClosedLoop loop(XrRun::Config(), replay, graph, model);
  loop.Run();
  EXPECT_EQ(loop.recorder().command(), live.loop.recorder().command());
  EXPECT_EQ(loop.recorder().follower(), live.loop.recorder().follower());

  // A pipeline that reads no recorded device is refused, naming both sides.
  retarget::Graph joints = pipeline::LoadPipelineFile(Repo(tb::testing::kSo101TaskPipeline));
  XrReplay unread(devices::LoadXrTrace(path), "xr:figure8.mcap");
  EXPECT_THAT([&] { unread.Bind(joints); },
              ThrowsMessage<Error>(HasSubstr("xr:figure8.mcap: the pipeline reads none of the recorded XR devices "
                                             "[controller_right]")));
}

// The Franka stack pipeline (scenes/pipelines/franka_stack_xr.yaml, as tests/scenarios/franka_stack_xr.yaml runs
// it) moves the controller by a required world_T_anchor ValueInput. The loop feeds it for any XR stream, so the
// figure eight replayed from its recording drives the Panda exactly as the live figure eight does.
TEST(XrLoopTest, TheFrankaStackReplaysFromARecordingAsTheLiveFigureEight) {
  tb::testing::ScratchDir dir;
  const std::string path = (dir.path() / "figure8.mcap").string();
  RecordFigureEight(path);
  ClosedLoopConfig config = XrRun::Config();
  config.task.gripper_joint = "finger_joint1";
  config.task.gripper_input = sim::GripperInput::kOpenSigned;  // GripperRetargeter: -1 closed
  config.task.X_FL = {0.5, 0, 0.4, 0, 0, 0, 1};                 // the figure 0.5 m in front of the base, 0.4 m up
  config.initial_pose = "home";
  const sim::Model model = sim::Model::FromFile(Repo(tb::testing::kPandaScene));

  retarget::Graph live_graph = pipeline::LoadPipelineFile(Repo(kFrankaPipeline));
  FigureEightController live_stream;
  ClosedLoop live(config, live_stream, live_graph, model);
  live.Run();
  retarget::Graph replay_graph = pipeline::LoadPipelineFile(Repo(kFrankaPipeline));
  XrReplay replay_stream(devices::LoadXrTrace(path), "xr:" + path);
  ClosedLoop replay(config, replay_stream, replay_graph, model);
  replay.Run();
  const scoring::RunScores scores = replay.ComputeScores();  // also fills the recorder's end-effector poses

  EXPECT_EQ(live.stats().frames_to_graph, live.stats().ticks);
  EXPECT_EQ(replay.stats().frames_to_graph, replay.stats().ticks);
  EXPECT_EQ(replay.stats().ik_not_converged, 0);
  ASSERT_TRUE(scores.ee.has_value());
  const std::span<const Pose> target = replay.recorder().ee_target();
  ASSERT_FALSE(target.empty());
  // The command did follow the figure: it spans most of its 8 cm width.
  double widest_mm = 0.0;
  for (const Pose& pose : target) widest_mm = std::max(widest_mm, scoring::PositionErrorMm(target.front(), pose));
  EXPECT_GT(widest_mm, 30.0);
  EXPECT_EQ(replay.recorder().command(), live.recorder().command());
  EXPECT_EQ(replay.recorder().follower(), live.recorder().follower());
}

// The anchor feeder on its own: the fixed transform moves a ControllerTransform's output, a leaf the stream already
// fed keeps the stream's value, a graph without the leaf is fed nothing, and a leaf of the wrong type is refused.
TEST(XrLoopTest, TheAnchorFeederFeedsTheFixedTransformWhereTheStreamDidNot) {
  retarget::Graph graph = pipeline::ParsePipeline(R"(nodes:
  - {id: controllers, kind: ControllersSource}
  - {id: world_T_anchor, kind: ValueInput, config: {type: TransformMatrix}}
  - id: moved
    kind: ControllerTransform
    inputs:
      controller_right: [controllers, controller_right]
      transform: [world_T_anchor, value]
outputs: {right: [moved, controller_right]}
)",
                                                  "anchor.yaml");
  XrAnchorConfig config;
  config.world_T_anchor.topRightCorner<3, 1>() = Eigen::Vector3d(1.0, 0.0, 0.0);  // +1 m in x
  XrAnchorFeeder feeder(config);
  feeder.Bind(graph);
  ASSERT_TRUE(feeder.bound());
  FigureEightController stream;  // the grip at the tracking origin at t = 0
  stream.Bind(graph);
  const auto grip_x = [&](bool stream_feeds_anchor) {
    stream.Write(0, graph);
    if (stream_feeds_anchor) {
      retarget::WriteTransform(Eigen::Matrix4d::Identity(),
                               graph.leaf_input(graph.FindLeafInput("world_T_anchor", "value")).mutable_array<float>(0));
    }
    feeder.Write(graph);
    graph.Compute({retarget::GraphTime{0, 0}, false, retarget::ExecutionState::kRunning});
    return graph.output("right").array<float>(retarget::kControllerGripPosition)[0];
  };
  EXPECT_EQ(grip_x(false), 1.0f);
  EXPECT_EQ(grip_x(true), 0.0f);

  XrAnchorFeeder unused;
  retarget::Graph clutch = pipeline::LoadPipelineFile(Repo(kClutchPipeline));
  unused.Bind(clutch);
  EXPECT_FALSE(unused.bound());

  retarget::Graph wrong = pipeline::ParsePipeline(R"(nodes:
  - {id: world_T_anchor, kind: ControllersSource}
outputs: {right: [world_T_anchor, controller_right]}
)",
                                                  "wrong.yaml");
  EXPECT_THAT([&] { unused.Bind(wrong); },
              ThrowsMessage<Error>(HasSubstr("XR anchor: leaf 'world_T_anchor.deviceio_controller_left' is ")));
}

// A stream bound to a pipeline made for another stream names the leaf it writes, what it expects there and the leaves
// the pipeline has; a leaf of the right name but another type is refused with both types.
TEST(XrLoopTest, AStreamNamesTheLeafItNeedsAndTheLeavesThePipelineHas) {
  retarget::Graph pedals = pipeline::ParsePipeline(R"(nodes:
  - {id: pedals, kind: Generic3AxisPedalSource}
outputs: {pedals: [pedals, pedals]}
)",
                                                   "pedals.yaml");
  FigureEightController figure8;
  EXPECT_THAT([&] { figure8.Bind(pedals); },
              ThrowsMessage<Error>(HasSubstr(
                  "xr:figure8: the pipeline has no leaf input 'controllers.deviceio_controller_right' to write a "
                  "ControllerInput (a ControllersSource's deviceio_controller_left/right) into; its leaf inputs are "
                  "[pedals.deviceio_pedals] (give --pipeline one made for xr:figure8)")));
  retarget::Graph misnamed = pipeline::ParsePipeline(R"(nodes:
  - {id: controllers, kind: Generic3AxisPedalSource}
outputs: {pedals: [controllers, pedals]}
)",
                                                     "misnamed.yaml");
  FigureEightControllerConfig config;
  config.input = "deviceio_pedals";
  FigureEightController wrong_type(config);
  EXPECT_THAT([&] { wrong_type.Bind(misnamed); },
              ThrowsMessage<Error>(HasSubstr("xr:figure8: leaf input 'controllers.deviceio_pedals' is ")));
}

// Hands, head and pedals replay too: each recorded device into its source's leaf, every slot, on the recording's
// clock from its first sample; absent before a device's first sample and while it is recorded inactive.
TEST(XrLoopTest, RecordedHandsHeadAndPedalsReplayIntoTheirSources) {
  devices::XrTrace trace;
  devices::HandSample hand;
  hand.present = true;
  hand[devices::HandJoint::kIndexTip].pose = {{0.1f, 0.2f, 0.3f}, {0.f, 0.f, 1.f, 0.f}, true};
  hand[devices::HandJoint::kIndexTip].radius = 0.007f;
  trace.right_hand.samples = {{1'000'000'000, hand}, {1'050'000'000, devices::HandSample{}}};  // then inactive
  devices::HeadSample head;
  head.present = true;
  head.pose = {{0.f, 1.6f, 0.f}, {0.f, 0.f, 0.f, 1.f}, true};
  trace.head.samples = {{1'020'000'000, head}};
  devices::PedalSample pedal;
  pedal.present = true;
  pedal.right_pedal = 0.5f;
  pedal.rudder = -0.25f;
  trace.pedals.samples = {{1'000'000'000, pedal}};

  retarget::Graph graph = pipeline::ParsePipeline(R"(nodes:
  - {id: hands, kind: HandsSource}
  - {id: head, kind: HeadSource}
  - {id: pedals, kind: Generic3AxisPedalSource}
outputs: {right: [hands, hand_right], left: [hands, hand_left], head: [head, head], pedals: [pedals, pedals]}
)",
                                                  "replay.yaml");
  XrReplay replay(std::move(trace), "xr:test.mcap");
  replay.Bind(graph);
  const auto at = [&](std::int64_t t_ns) {
    replay.Write(t_ns, graph);
    graph.Compute({retarget::GraphTime{t_ns, t_ns}, false, retarget::ExecutionState::kRunning});
  };
  at(0);  // the recording's first sample (1 s on its clock) is sim time 0
  const retarget::GroupBuffer& right = graph.output("right");
  ASSERT_TRUE(right.present());
  EXPECT_FALSE(graph.output("left").present());  // not recorded
  EXPECT_FALSE(graph.output("head").present());  // its first sample is 20 ms in
  EXPECT_FLOAT_EQ(right.array<float>(retarget::kHandJointPositions)[3 * 10 + 1], 0.2f);
  EXPECT_FLOAT_EQ(right.array<float>(retarget::kHandJointOrientations)[4 * 10 + 2], 1.0f);
  EXPECT_FLOAT_EQ(right.array<float>(retarget::kHandJointRadii)[10], 0.007f);
  EXPECT_EQ(right.array<std::uint8_t>(retarget::kHandJointValid)[10], 1);
  EXPECT_EQ(right.array<std::uint8_t>(retarget::kHandJointValid)[9], 0);
  EXPECT_EQ(graph.output("pedals").float_at(retarget::kPedalRightPedal), 0.5);
  EXPECT_EQ(graph.output("pedals").float_at(retarget::kPedalRudder), -0.25);
  at(30'000'000);
  ASSERT_TRUE(graph.output("head").present());
  EXPECT_FLOAT_EQ(graph.output("head").array<float>(retarget::kHeadPosition)[1], 1.6f);
  EXPECT_TRUE(graph.output("head").bool_at(retarget::kHeadIsValid));
  at(60'000'000);
  EXPECT_FALSE(graph.output("right").present());  // recorded inactive from 50 ms
  EXPECT_TRUE(graph.output("pedals").present());   // the last pedal sample holds
}

TEST(XrLoopTest, AStreamWhoseLeafIsMissingIsRefused) {
  const sim::Model model = sim::Model::FromFile(Repo(kSo101Scene));
  retarget::Graph graph = pipeline::LoadPipelineFile(Repo(kClutchPipeline));
  FigureEightControllerConfig config;
  config.node = "hands";
  FigureEightController stream(config);
  EXPECT_THAT([&] { ClosedLoop(XrRun::Config(), stream, graph, model); },
              ThrowsMessage<Error>(HasSubstr("hands")));
  EXPECT_THAT([] { FigureEightController(FigureEightControllerConfig{.period_s = 0.0}); },
              ThrowsMessage<Error>(HasSubstr("period_s must be > 0, got 0")));
}

}  // namespace
}  // namespace tb::loop
