// A mobile base (scenes/mobile_base.xml) driven in the loop by the locomotion retargeters: the synthetic foot pedal
// (xr:pedals) through FootPedalRootCmdRetargeter and the synthetic thumbsticks (xr:thumbsticks) through
// LocomotionRootCmdRetargeter. The command follows the retargeters' formulas, the base tracks it in its own frame
// (after it has turned, too), a command is turned into the world by the base's yaw, bad set-ups are refused naming
// what is missing, and runs are bit-identical. The streams' samples, recorded to MCAP and replayed, give the same
// runs: the synthetic streams and the replay write the graph through the same converters.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <initializer_list>
#include <numbers>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "devices/mcap/xr_recorder.h"
#include "devices/replay/xr_trace.h"
#include "retarget/core/error.h"
#include "retarget/pipeline/pipeline_file.h"
#include "sim/loop/closed_loop.h"
#include "sim/loop/xr_base_streams.h"
#include "sim/mujoco/base_action.h"
#include "sim/mujoco/model.h"
#include "tests/support/repo.h"
#include "tests/support/scratch_dir.h"

namespace tb::loop {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using tb::testing::Repo;

constexpr const char* kBaseScene = "scenes/mobile_base.xml";
constexpr const char* kPedalPipeline = "scenes/pipelines/mobile_base_foot_pedal.yaml";
constexpr const char* kLocomotionPipeline = "scenes/pipelines/mobile_base_locomotion.yaml";
constexpr double kPedalRunS = 13.0;       // the pedal schedule ends at 12.5 s
constexpr double kThumbstickRunS = 13.5;  // the thumbstick schedule ends at 13 s
constexpr double kTickS = 0.01;           // 100 Hz

// The command is the retargeter's float32 output turned into the world and back (no clamping on these schedules):
// float32 rounding of values up to 1.
constexpr double kCommandTol = 1e-6;
// On a plateau (0.5 s or more after a ramp ends) a first-order velocity loop with tau = 25 ms has settled to
// e^-20 of the step: what is left is the yaw turning within a tick (at most 0.6 rad/s x 10 ms x 0.5 m/s).
constexpr double kPlateauVelocityTol = 2e-3;  // m/s, rad/s
constexpr double kPlateauHipTol = 1e-4;       // m
// Whole-run scores: the ramps (0.2 s smoothsteps, at most 3.75 m/s^2 and 4.5 rad/s^2 on these schedules) are
// followed tau = 25 ms behind, about 0.09 m/s at the steepest point; the hip ramps (0.35 m/s) 2 / omega = 33 ms
// behind, about 12 mm.
// Measured: vel_x rmse 0.016 / 0.012 m/s (pedals / thumbsticks), max 0.073 m/s; yaw rate rmse 0.012 / 0.014 rad/s;
// hip p95 0 / 0.0096 m (tests/scenarios/mobile_base_*.yaml).
constexpr double kVelocityRmseTol = 0.03;   // m/s
constexpr double kVelocityMaxTol = 0.1;     // m/s
constexpr double kYawRateRmseTol = 0.025;   // rad/s
constexpr double kHipP95Tol = 0.015;        // m

std::size_t TickAt(double t_s) { return static_cast<std::size_t>(std::llround(t_s / kTickS)); }

// FootPedalRootCmdRetargeter in horizontal mode with its defaults (retarget/nodes/locomotion_retargeters.h).
sim::BaseVector FootPedalCommand(const std::array<double, 3>& pedals) {
  const auto deadzone = [](double v) { return std::abs(v) <= 0.05 ? 0.0 : v; };
  const double left = deadzone(pedals[0]);
  const double right = deadzone(pedals[1]);
  const double rudder = pedals[2];
  const double pressed = std::max(left, right);
  sim::BaseVector command = {std::clamp(right - left, -1.0, 1.0), 0.0, 0.0, 0.72};
  if (pressed > 0.1) {
    if (std::abs(rudder) > 0.2) command = {0.0, std::clamp(rudder * pressed, -1.0, 1.0), 0.0, 0.72};
  } else if (std::abs(rudder) > 0.1) {
    command[2] = std::clamp(rudder, -1.0, 1.0);
  }
  return command;
}

template <typename Stream>
struct BaseRun {
  sim::Model model;
  retarget::Graph graph;
  Stream stream;
  ClosedLoop loop;
  scoring::RunScores scores;

  BaseRun(const char* pipeline, double duration_s)
      : model(sim::Model::FromFile(Repo(kBaseScene))),
        graph(pipeline::LoadPipelineFile(Repo(pipeline))),
        loop(Config(duration_s), stream, graph, model) {
    loop.Run();
    scores = loop.ComputeScores();
  }
  static ClosedLoopConfig Config(double duration_s) {
    ClosedLoopConfig config;
    config.duration_s = duration_s;
    config.action_mode = ActionMode::kBase;
    return config;
  }
  // Channel c (kBaseChannels order) at tick k.
  double command(std::size_t k, std::size_t c) const {
    return loop.base_recorder()->command()(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(c));
  }
  double achieved(std::size_t k, std::size_t c) const {
    return loop.base_recorder()->follower()(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(c));
  }
  double pose(std::size_t k, std::size_t i) const { return loop.base_pose()[k * 3 + i]; }
  const scoring::ErrorStats& error(std::size_t c) const { return scores.base.at(c).command_vs_follower.error; }
};

using PedalRun = BaseRun<PedalStream>;
using ThumbstickRun = BaseRun<ThumbstickStream>;

enum Channel : std::size_t { kVelX, kVelY, kYawRate, kHip };

TEST(BaseLoopTest, FootPedalCommandFollowsTheRetargeterAndTheBaseTracksIt) {
  PedalRun run(kPedalPipeline, kPedalRunS);
  const ClosedLoopStats& stats = run.loop.stats();
  EXPECT_EQ(stats.frames_to_graph, stats.ticks);
  EXPECT_EQ(stats.actions_applied, stats.ticks);
  EXPECT_EQ(stats.clamped_targets, 0);
  EXPECT_EQ(stats.non_finite_targets, 0);
  EXPECT_EQ(stats.world_contact_ticks, 0);
  EXPECT_EQ(stats.placed_at_tick, 0);
  EXPECT_TRUE(run.scores.joints.empty());
  ASSERT_EQ(run.scores.base.size(), 4u);
  for (std::size_t c = 0; c < kBaseChannels.size(); ++c) EXPECT_EQ(run.scores.base[c].name, kBaseChannels[c]);

  // Every tick's command is the retargeter's formula of that tick's pedals.
  for (std::size_t k = 0; k < run.loop.base_recorder()->num_ticks(); ++k) {
    const sim::BaseVector expected = FootPedalCommand(run.stream.Pedals(static_cast<double>(k) * kTickS));
    for (std::size_t c = 0; c < 4; ++c) ASSERT_NEAR(run.command(k, c), expected[c], kCommandTol) << "tick " << k;
  }
  // Plateaus: forward, backward, strafe left, yaw left.
  const auto expect_plateau = [&](double t_s, const sim::BaseVector& expected) {
    const std::size_t k = TickAt(t_s);
    for (std::size_t c = 0; c < 3; ++c) {
      EXPECT_NEAR(run.command(k, c), expected[c], kCommandTol) << "t " << t_s << " channel " << kBaseChannels[c];
      EXPECT_NEAR(run.achieved(k, c), expected[c], kPlateauVelocityTol) << "t " << t_s << " " << kBaseChannels[c];
    }
    EXPECT_NEAR(run.achieved(k, kHip), 0.72, kPlateauHipTol);
  };
  expect_plateau(1.5, {0.5, 0.0, 0.0, 0.72});
  expect_plateau(4.0, {-0.5, 0.0, 0.0, 0.72});
  expect_plateau(6.5, {0.0, 0.5, 0.0, 0.72});
  expect_plateau(9.0, {0.0, 0.0, 0.6, 0.72});
  // After the turn: forward pedal R = 0.5 is 0.5 m/s along the base's own x, which now points elsewhere.
  const std::size_t k = TickAt(11.5);
  const double yaw = run.pose(k, 2);
  EXPECT_GT(yaw, 0.9);  // about 0.6 rad/s x 1.8 s
  expect_plateau(11.5, {0.5, 0.0, 0.0, 0.72});
  const double dx = (run.pose(k + 10, 0) - run.pose(k, 0)) / (10 * kTickS);
  const double dy = (run.pose(k + 10, 1) - run.pose(k, 1)) / (10 * kTickS);
  EXPECT_NEAR(dx, 0.5 * std::cos(yaw), kPlateauVelocityTol);
  EXPECT_NEAR(dy, 0.5 * std::sin(yaw), kPlateauVelocityTol);

  EXPECT_LT(run.error(kVelX).rmse, kVelocityRmseTol);
  EXPECT_LT(run.error(kVelX).max_abs, kVelocityMaxTol);
  EXPECT_LT(run.error(kVelY).rmse, kVelocityRmseTol);
  EXPECT_LT(run.error(kYawRate).rmse, kYawRateRmseTol);
  EXPECT_LT(run.error(kHip).p95_abs, kPlateauHipTol);  // the hip holds at 0.72 m throughout
  // The base follows about one time constant (25 ms) behind the command written at a tick's start, less the tick
  // (10 ms) by which the achieved velocity, sampled at the tick's end, is ahead, plus half a tick of the held
  // command: about 20 ms (18 ms measured).
  const scoring::LagEstimate& lag = run.scores.base[kVelX].command_vs_follower.lag;
  ASSERT_TRUE(lag.lag_s.has_value());
  EXPECT_NEAR(*lag.lag_s, 0.02, 0.01);
}

TEST(BaseLoopTest, ThumbsticksCommandFollowsTheRetargeterAndTheBaseTracksIt) {
  ThumbstickRun run(kLocomotionPipeline, kThumbstickRunS);
  EXPECT_EQ(run.loop.stats().clamped_targets, 0);
  EXPECT_EQ(run.loop.stats().world_contact_ticks, 0);
  // LocomotionRootCmdRetargeter with movement_scale 0.5, rotation_scale 0.35, dt 0.01: the hip integrates from
  // 0.72 every frame, clamped to [0.4, 1.0].
  double hip = 0.72;
  for (std::size_t k = 0; k < run.loop.base_recorder()->num_ticks(); ++k) {
    const std::array<double, 4> sticks = run.stream.Sticks(static_cast<double>(k) * kTickS);
    hip = std::clamp(hip + sticks[3] * 0.01 * 0.35, 0.4, 1.0);
    ASSERT_NEAR(run.command(k, kVelX), 0.5 * sticks[1], kCommandTol) << "tick " << k;
    ASSERT_NEAR(run.command(k, kVelY), -0.5 * sticks[0], kCommandTol) << "tick " << k;
    ASSERT_NEAR(run.command(k, kYawRate), -sticks[2], kCommandTol) << "tick " << k;
    ASSERT_NEAR(run.command(k, kHip), hip, kCommandTol) << "tick " << k;
  }
  EXPECT_NEAR(run.achieved(TickAt(1.5), kVelX), 0.5, kPlateauVelocityTol);
  EXPECT_NEAR(run.achieved(TickAt(4.0), kVelY), -0.5, kPlateauVelocityTol);  // left_x right: strafe right
  EXPECT_NEAR(run.achieved(TickAt(6.5), kYawRate), 0.8, kPlateauVelocityTol);
  // Hip down to 0.72 - 0.35 x 0.8 s = 0.44 m and back.
  EXPECT_NEAR(run.command(TickAt(9.25), kHip), 0.44, 0.005);
  EXPECT_NEAR(run.achieved(TickAt(9.25), kHip), 0.44, 0.005);
  EXPECT_NEAR(run.achieved(TickAt(10.75), kHip), 0.72, 0.005);
  // Forward again after a turn of about 0.8 x 1.8 rad: 0.5 m/s along the base's x.
  const std::size_t k = TickAt(12.0);
  EXPECT_GT(run.pose(k, 2), 1.2);
  EXPECT_NEAR(run.achieved(k, kVelX), 0.5, kPlateauVelocityTol);
  EXPECT_NEAR(run.achieved(k, kVelY), 0.0, kPlateauVelocityTol);

  EXPECT_LT(run.error(kVelX).rmse, kVelocityRmseTol);
  EXPECT_LT(run.error(kVelY).rmse, kVelocityRmseTol);
  EXPECT_LT(run.error(kYawRate).rmse, kYawRateRmseTol);
  EXPECT_LT(run.error(kHip).p95_abs, kHipP95Tol);
}

TEST(BaseLoopTest, ACommandIsTurnedIntoTheWorldByTheBaseYaw) {
  const sim::Model model = sim::Model::FromFile(Repo(kBaseScene));
  sim::Data data(model);
  sim::Reset(model, data, "home");
  sim::BaseAction base(model);
  data.qpos()[2] = std::numbers::pi / 2;  // base_yaw: the base faces +y
  sim::Forward(model, data);
  base.Hold(data);
  const std::array<double, 4> forward = {1.0, 0.0, 0.0, 0.72};
  const sim::ActionApplyResult applied = base.Apply(forward, data);
  EXPECT_EQ(applied.clamped, 0u);
  EXPECT_EQ(applied.non_finite, 0u);
  for (int tick = 0; tick < 50; ++tick) {  // 0.5 s
    base.Refresh(data);
    for (int s = 0; s < 5; ++s) sim::Step(model, data);
  }
  const std::array<double, 3> pose = base.Pose2d(data);
  EXPECT_NEAR(pose[0], 0.0, 1e-9);                       // no motion along the world's x
  EXPECT_NEAR(pose[1], 0.5 - 0.025, 0.005);             // 0.5 s at 1 m/s, less one time constant
  EXPECT_NEAR(pose[2], std::numbers::pi / 2, 1e-12);    // no yaw
  const sim::BaseVector measured = base.Measure(data);
  EXPECT_NEAR(measured[0], 1.0, 1e-6);  // forward in the base's frame
  EXPECT_NEAR(measured[1], 0.0, 1e-9);
  EXPECT_NEAR(base.commanded()[0], 1.0, 1e-12);
}

TEST(BaseLoopTest, TheAdapterClampsAndSkipsNonFiniteEntries) {
  const sim::Model model = sim::Model::FromFile(Repo(kBaseScene));
  sim::Data data(model);
  sim::Reset(model, data, "home");
  sim::BaseAction base(model);
  base.Hold(data);
  const std::array<double, 4> too_much = {5.0, 0.0, 0.0, 2.0};  // ctrlrange +-2 m/s; hip [0.4, 1.0]
  EXPECT_EQ(base.Apply(too_much, data).clamped, 2u);
  EXPECT_DOUBLE_EQ(base.commanded()[0], 2.0);
  EXPECT_DOUBLE_EQ(base.commanded()[3], 1.0);
  const std::array<double, 4> nan_hip = {0.5, 0.0, 0.0, std::nan("")};
  const sim::ActionApplyResult applied = base.Apply(nan_hip, data);
  EXPECT_EQ(applied.non_finite, 1u);
  EXPECT_EQ(applied.clamped, 1u);  // the held hip target 2.0, clamped again
  EXPECT_DOUBLE_EQ(base.commanded()[0], 0.5);
  EXPECT_DOUBLE_EQ(base.commanded()[3], 1.0);
  const std::array<double, 3> short_action = {0.0, 0.0, 0.0};
  EXPECT_THAT([&] { base.Apply(short_action, data); }, ThrowsMessage<Error>(HasSubstr("expected 4")));
}

// The scene's text without the lines that hold any of `parts`.
std::string SceneWithout(std::initializer_list<std::string_view> parts) {
  std::ifstream file(Repo(kBaseScene));
  std::ostringstream text;
  std::string line;
  while (std::getline(file, line)) {
    if (std::none_of(parts.begin(), parts.end(), [&](std::string_view p) { return line.find(p) != line.npos; })) {
      text << line << '\n';
    }
  }
  return text.str();
}

TEST(BaseLoopTest, AMissingActuatorOrJointIsNamed) {
  const sim::Model no_hip = sim::Model::FromString(SceneWithout({"<position name=\"hip_height_pos\"", "<key "}),
                                                      "no_hip.xml");  // the keyframe's ctrl counts 4 actuators
  retarget::Graph graph = pipeline::LoadPipelineFile(Repo(kPedalPipeline));
  PedalStream stream;
  EXPECT_THAT([&] { ClosedLoop(PedalRun::Config(1.0), stream, graph, no_hip); },
              ThrowsMessage<Error>(AllOf(HasSubstr("no_hip.xml"), HasSubstr("no actuator 'hip_height_pos'"),
                                         HasSubstr("joint 'hip_height'"))));
  const sim::Model model = sim::Model::FromFile(Repo(kBaseScene));
  EXPECT_THAT([&] { sim::BaseAction(model, sim::BaseActionConfig{.yaw_joint = "base_heading"}); },
              ThrowsMessage<Error>(HasSubstr("no joint 'base_heading'")));
  EXPECT_THAT([&] { sim::BaseAction(model, sim::BaseActionConfig{.x_joint = "base_yaw"}); },
              ThrowsMessage<Error>(HasSubstr("joint 'base_yaw' (the base's x slide) is a hinge joint")));
  EXPECT_THAT([&] { sim::BaseAction(model, sim::BaseActionConfig{.x_actuator = "base_y_vel"}); },
              ThrowsMessage<Error>(HasSubstr("actuator 'base_y_vel' does not drive joint 'base_x'")));
  // The SO-101 is no base.
  const sim::Model arm = sim::Model::FromFile(Repo(tb::testing::kSo101Scene));
  EXPECT_THAT([&] { ClosedLoop(PedalRun::Config(1.0), stream, graph, arm); },
              ThrowsMessage<Error>(HasSubstr("has no joint 'base_x'")));
}

TEST(BaseLoopTest, AnActionOfTheWrongWidthOrOrderIsRefused) {
  const sim::Model model = sim::Model::FromFile(Repo(kBaseScene));
  PedalStream stream;
  const auto pipeline = [](const std::string& output_order) {
    return "nodes:\n"
           "  - {id: pedals, kind: Generic3AxisPedalSource}\n"
           "  - id: foot_pedal\n"
           "    kind: FootPedalRootCmdRetargeter\n"
           "    inputs: {pedals: [pedals, pedals]}\n"
           "  - id: action_reorderer\n"
           "    kind: TensorReorderer\n"
           "    config:\n"
           "      inputs:\n"
           "        - {name: root_command, type: array, elements: [vel_x, vel_y, rot_vel_z, hip_height]}\n"
           "      output_order: " + output_order + "\n"
           "    inputs: {root_command: [foot_pedal, root_command]}\n"
           "outputs:\n"
           "  action: [action_reorderer, output]\n";
  };
  retarget::Graph three = pipeline::ParsePipeline(pipeline("[vel_x, vel_y, rot_vel_z]"), "three.yaml");
  EXPECT_THAT([&] { ClosedLoop(PedalRun::Config(1.0), stream, three, model); },
              ThrowsMessage<Error>(HasSubstr("to hold 4 values [vel_x, vel_y, rot_vel_z, hip_height], got 3")));
  retarget::Graph swapped = pipeline::ParsePipeline(pipeline("[vel_y, vel_x, rot_vel_z, hip_height]"), "swap.yaml");
  EXPECT_THAT([&] { ClosedLoop(PedalRun::Config(1.0), stream, swapped, model); },
              ThrowsMessage<Error>(HasSubstr("in the order [vel_x, vel_y, rot_vel_z, hip_height]")));
}

TEST(BaseLoopTest, RunsAreDeterministic) {
  PedalRun first(kPedalPipeline, 4.0);
  PedalRun second(kPedalPipeline, 4.0);
  EXPECT_EQ(first.loop.base_recorder()->command(), second.loop.base_recorder()->command());
  EXPECT_EQ(first.loop.base_recorder()->follower(), second.loop.base_recorder()->follower());
  const std::span<const double> a = first.loop.base_pose();
  const std::span<const double> b = second.loop.base_pose();
  ASSERT_EQ(a.size(), b.size());
  EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin()));
  // And a second run of the same loop replays the stream from the start.
  const Eigen::MatrixXd before = first.loop.base_recorder()->follower();
  first.loop.Run();
  EXPECT_EQ(first.loop.base_recorder()->follower(), before);
}

// Each stream's samples at every tick, recorded in Isaac Teleop's layouts and replayed (XrReplay): the base runs
// as it does live, bit for bit, float32 samples included.
TEST(BaseLoopTest, RecordedPedalsAndThumbsticksReplayAsTheLiveStreams) {
  tb::testing::ScratchDir dir;
  const std::string pedals_path = (dir.path() / "pedals.mcap").string();
  const std::string sticks_path = (dir.path() / "thumbsticks.mcap").string();
  {
    const PedalStream pedals;
    const ThumbstickStream sticks;
    mcap::XrRecorder pedal_recorder(pedals_path);
    mcap::XrRecorder stick_recorder(sticks_path);
    for (std::size_t k = 0; k <= TickAt(kThumbstickRunS); ++k) {
      const auto t_ns = static_cast<std::int64_t>(std::llround(static_cast<double>(k) * kTickS * 1e9));
      pedal_recorder.Write(pedals.Sample(t_ns));
      stick_recorder.Write(sticks.Sample(t_ns, devices::Side::kLeft), devices::Side::kLeft);
      stick_recorder.Write(sticks.Sample(t_ns, devices::Side::kRight), devices::Side::kRight);
    }
    pedal_recorder.Close();
    stick_recorder.Close();
  }
  const auto replayed = [](const std::string& path, const char* pipeline, double duration_s) {
    const sim::Model model = sim::Model::FromFile(Repo(kBaseScene));
    retarget::Graph graph = pipeline::LoadPipelineFile(Repo(pipeline));
    XrReplay replay(devices::LoadXrTrace(path), "xr:" + path);
    ClosedLoop loop(PedalRun::Config(duration_s), replay, graph, model);
    loop.Run();
    return std::pair<Eigen::MatrixXd, Eigen::MatrixXd>{loop.base_recorder()->command(),
                                                       loop.base_recorder()->follower()};
  };
  const PedalRun pedals(kPedalPipeline, kPedalRunS);
  const auto [pedal_command, pedal_follower] = replayed(pedals_path, kPedalPipeline, kPedalRunS);
  EXPECT_EQ(pedal_command, pedals.loop.base_recorder()->command());
  EXPECT_EQ(pedal_follower, pedals.loop.base_recorder()->follower());
  const ThumbstickRun sticks(kLocomotionPipeline, kThumbstickRunS);
  const auto [stick_command, stick_follower] = replayed(sticks_path, kLocomotionPipeline, kThumbstickRunS);
  EXPECT_EQ(stick_command, sticks.loop.base_recorder()->command());
  EXPECT_EQ(stick_follower, sticks.loop.base_recorder()->follower());

  // The samples are the schedules' values in float32.
  const ThumbstickStream stream;
  const devices::ControllerSample right = stream.Sample(6'000'000'000, devices::Side::kRight);  // the yaw plateau
  EXPECT_EQ(right.thumbstick_x, static_cast<float>(stream.Sticks(6.0)[2]));
  EXPECT_TRUE(right.grip.valid && right.aim.valid);
  EXPECT_EQ(stream.Sample(6'000'000'000, devices::Side::kLeft).thumbstick_y, 0.0f);
}

TEST(BaseLoopTest, TheStreamsRefuseBadSchedules) {
  EXPECT_THAT([] { PedalStream(PedalStreamConfig{.ramp_s = 0.0}); },
              ThrowsMessage<Error>(HasSubstr("xr:pedals: ramp_s must be > 0, got 0")));
  EXPECT_THAT([] { PedalStream(PedalStreamConfig{.phases = {{0.0, 1.0, 0.0, 1.5, 0.0}}}); },
              ThrowsMessage<Error>(HasSubstr("right pedal must be in [0, 1], got 1.5")));
  EXPECT_THAT([] { ThumbstickStream(ThumbstickStreamConfig{.phases = {{0.0, 1.0, 0.0, 0.0, 0.0, 0.0}, {0.5, 2.0, 0.0, 0.0, 0.0, 0.0}}}); },
              ThrowsMessage<Error>(HasSubstr("phases must be in order and not overlap")));
  // A pedal stream on a controllers pipeline: the leaf is named.
  const sim::Model model = sim::Model::FromFile(Repo(kBaseScene));
  retarget::Graph graph = pipeline::LoadPipelineFile(Repo(kLocomotionPipeline));
  PedalStream stream;
  EXPECT_THAT([&] { ClosedLoop(PedalRun::Config(1.0), stream, graph, model); },
              ThrowsMessage<Error>(HasSubstr("pedals")));
}

}  // namespace
}  // namespace tb::loop
