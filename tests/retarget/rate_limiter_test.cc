// The rate-limiting safety harness: upstream's test_rate_limiter.py scenarios
// (NVIDIA/IsaacTeleop@eb2cbd57:src/core/retargeting_engine_tests/python/) and teleopbench's additions (an absent
// output before the first valid frame, live-tuned limits, reset).

#include "retarget/graph/parameter_state.h"
#include "retarget/nodes/rate_limiters.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"
#include "retarget/graph/graph.h"
#include "retarget/nodes/joint_state_retargeter.h"

namespace tb::retarget {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

// Double arithmetic on short decimals (the limiter state and the free functions are double).
constexpr double kTol = 1e-9;
// The EE pose travels as float32 both ways, as upstream's: each value is rounded twice (input and output), at most
// ~6e-8 relative each for |values| <= 1. 1e-6 leaves headroom and is still 5000x finer than the 5 mm steps tested.
constexpr double kFloat32Tol = 1e-6;
// Upstream's own tolerance for the angle reached by a clamped rotation.
constexpr double kAngleTol = 1e-4;
constexpr std::int64_t kFrameNs = 20'000'000;  // 20 ms

const std::vector<std::string> kJoints = {"shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll"};

ComputeContext At(std::int64_t real_time_ns, bool reset = false) {
  return {GraphTime{0, real_time_ns}, reset, ExecutionState::kRunning};
}

Eigen::Quaterniond Rz(double angle) { return Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ())); }
Eigen::Quaterniond Ry(double angle) { return Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY())); }

/// [x, y, z, qx, qy, qz, qw].
std::vector<double> PoseValues(const Eigen::Vector3d& position,
                               const Eigen::Quaterniond& orientation = Eigen::Quaterniond::Identity()) {
  return {position.x(),      position.y(),      position.z(),     orientation.x(),
          orientation.y(),   orientation.z(),   orientation.w()};
}
std::vector<double> AtX(double x, const Eigen::Quaterniond& orientation = Eigen::Quaterniond::Identity()) {
  return PoseValues(Eigen::Vector3d(x, 0.0, 0.0), orientation);
}

struct Pose {
  Eigen::Vector3d position;
  Eigen::Quaterniond orientation;
};

::testing::AssertionResult PositionNear(const Pose& actual, const Eigen::Vector3d& expected, double tol) {
  const double error = (actual.position - expected).norm();
  if (error <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "position [" << actual.position.transpose() << "] is " << error
                                       << " from [" << expected.transpose() << "] (tolerance " << tol << ")";
}

// A graph of one EePoseRateLimiter fed from outside.
class EeGraph {
 public:
  explicit EeGraph(RateLimiterConfig config = {}) {
    GraphBuilder builder;
    NodeHandle handle = builder.Add<EePoseRateLimiter>("limiter", std::move(config));
    node_ = &handle.mutable_node();
    graph_ = std::make_unique<Graph>(std::move(builder).Build(OutputCombiner({{"pose", handle.Output("ee_pose")}})));
    input_ = graph_->FindLeafInput("limiter", "ee_pose");
  }
  /// Runs one frame; an empty `pose` means the input is absent. std::nullopt when the output is absent.
  std::optional<Pose> Run(const std::vector<double>& pose, std::int64_t real_time_ns, bool reset = false) {
    if (!pose.empty()) {
      std::span<float> in = graph_->leaf_input(input_).mutable_array<float>(0);
      for (std::size_t i = 0; i < pose.size(); ++i) in[i] = static_cast<float>(pose[i]);
    }
    graph_->Compute(At(real_time_ns, reset));
    const GroupBuffer& out = graph_->output("pose");
    if (!out.present()) return std::nullopt;
    const std::span<const float> p = out.array<float>(0);
    return Pose{Eigen::Vector3d(p[0], p[1], p[2]), Eigen::Quaterniond(p[6], p[3], p[4], p[5])};
  }
  /// Runs a frame that must produce an output.
  Pose RunPresent(const std::vector<double>& pose, std::int64_t real_time_ns, bool reset = false) {
    std::optional<Pose> out = Run(pose, real_time_ns, reset);
    EXPECT_TRUE(out.has_value()) << "the output is absent at t = " << real_time_ns << " ns";
    return out.value_or(Pose{Eigen::Vector3d::Constant(std::nan("")), Eigen::Quaterniond::Identity()});
  }
  ParameterState& parameters() { return *node_->parameter_state(); }

 private:
  std::unique_ptr<Graph> graph_;
  LeafInputId input_;
  Node* node_;
};

// A graph of one JointRateLimiter over kJoints fed from outside.
class JointGraph {
 public:
  explicit JointGraph(RateLimiterConfig config = {}) {
    GraphBuilder builder;
    NodeHandle handle = builder.Add<JointRateLimiter>("limiter", kJoints, std::move(config));
    node_ = &handle.mutable_node();
    graph_ = std::make_unique<Graph>(
        std::move(builder).Build(OutputCombiner({{"targets", handle.Output("joint_targets")}})));
    input_ = graph_->FindLeafInput("limiter", "joint_targets");
  }
  /// Runs one frame; an empty `targets` means the input is absent. std::nullopt when the output is absent.
  std::optional<std::vector<double>> Run(const std::vector<double>& targets, std::int64_t real_time_ns,
                                         bool reset = false) {
    GroupBuffer& in = graph_->leaf_input(input_);
    for (std::size_t i = 0; i < targets.size(); ++i) in.set_float(i, targets[i]);
    graph_->Compute(At(real_time_ns, reset));
    const GroupBuffer& out = graph_->output("targets");
    if (!out.present()) return std::nullopt;
    std::vector<double> result;
    for (std::size_t i = 0; i < out.type().size(); ++i) result.push_back(out.float_at(i));
    return result;
  }
  std::vector<double> RunPresent(const std::vector<double>& targets, std::int64_t real_time_ns, bool reset = false) {
    std::optional<std::vector<double>> out = Run(targets, real_time_ns, reset);
    EXPECT_TRUE(out.has_value()) << "the output is absent at t = " << real_time_ns << " ns";
    return out.value_or(std::vector<double>(kJoints.size(), std::nan("")));
  }
  ParameterState& parameters() { return *node_->parameter_state(); }

 private:
  std::unique_ptr<Graph> graph_;
  LeafInputId input_;
  Node* node_;
};

void ExpectAllNear(const std::vector<double>& actual, const std::vector<double>& expected, double tol) {
  ASSERT_EQ(actual.size(), expected.size());
  for (std::size_t i = 0; i < actual.size(); ++i) EXPECT_NEAR(actual[i], expected[i], tol) << "joint " << kJoints[i];
}

std::vector<double> Filled(double value) { return std::vector<double>(kJoints.size(), value); }

// ---- ClampedDt ----

TEST(ClampedDtTest, UpstreamTable) {
  const RateLimiterConfig config{.nominal_dt = 0.02, .max_dt = 0.1, .min_dt = 1e-4};
  EXPECT_NEAR(ClampedDt(std::nullopt, 123, config), 0.02, kTol);  // no previous stamp
  EXPECT_NEAR(ClampedDt(500, 500, config), 0.02, kTol);           // duplicate stamp
  EXPECT_NEAR(ClampedDt(500, 400, config), 0.02, kTol);           // the clock went backwards
  EXPECT_NEAR(ClampedDt(0, 20'000'000, config), 0.02, kTol);
  EXPECT_NEAR(ClampedDt(0, 5'000'000'000, config), 0.1, kTol);    // a stall is bounded by max_dt
  EXPECT_NEAR(ClampedDt(0, 10, config), 1e-4, kTol);              // 10 ns is raised to min_dt
}

TEST(ClampedDtTest, ExtremeStampsDoNotOverflow) {
  const RateLimiterConfig config;
  EXPECT_EQ(ClampedDt(std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::max(), config),
            config.max_dt);
}

// ---- LimitPositionStep (max step 0.01) ----

TEST(LimitPositionStepTest, WithinReachIsTheTarget) {
  const Eigen::Vector3d target(0.001, 0.0, 0.0);
  EXPECT_EQ(LimitPositionStep(Eigen::Vector3d::Zero(), target, 0.01), target);
}

TEST(LimitPositionStepTest, FarTargetIsApproachedAlongTheLine) {
  EXPECT_LT((LimitPositionStep(Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 0, 0), 0.01) -
             Eigen::Vector3d(0.01, 0, 0)).norm(), 1e-12);
  const Eigen::Vector3d diagonal = LimitPositionStep(Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(4, 5, 1), 0.01);
  EXPECT_LT((diagonal - Eigen::Vector3d(1.006, 1.008, 1.0)).norm(), 1e-12);  // a 3-4-5 triangle
}

TEST(LimitPositionStepTest, TargetEqualToPreviousIsTheTarget) {
  const Eigen::Vector3d point(0.3, -0.2, 0.1);
  EXPECT_EQ(LimitPositionStep(point, point, 0.01), point);
}

// ---- LimitOrientationStep (max angle 0.1) ----

TEST(LimitOrientationStepTest, WithinReachReachesTheTarget) {
  const Eigen::Quaterniond out = LimitOrientationStep(Eigen::Quaterniond::Identity(), Rz(0.01), 0.1);
  EXPECT_NEAR(out.angularDistance(Rz(0.01)), 0.0, kTol);
}

TEST(LimitOrientationStepTest, FarTargetAdvancesExactlyTheLimit) {
  const Eigen::Quaterniond out = LimitOrientationStep(Eigen::Quaterniond::Identity(), Rz(1.0), 0.1);
  EXPECT_NEAR(out.angularDistance(Eigen::Quaterniond::Identity()), 0.1, kTol);
  EXPECT_NEAR(out.angularDistance(Rz(0.1)), 0.0, kTol);  // about the target's axis
}

TEST(LimitOrientationStepTest, TargetOnTheOtherHemisphereTakesTheShortArc) {
  const Eigen::Quaterniond negated(-Rz(1.0).coeffs());  // the same rotation as Rz(1.0)
  const Eigen::Quaterniond out = LimitOrientationStep(Eigen::Quaterniond::Identity(), negated, 0.1);
  EXPECT_NEAR(out.angularDistance(Eigen::Quaterniond::Identity()), 0.1, kTol);
  EXPECT_NEAR(out.angularDistance(Rz(0.1)), 0.0, kTol);
  EXPECT_GT(out.w(), 0.0);  // on previous's hemisphere, so a stream of outputs never flips sign
}

TEST(LimitOrientationStepTest, IdenticalInputIsTheInput) {
  // Upstream allows 1e-6 (its angle is an acos); Eigen's angularDistance is an atan2, exact near zero.
  const Eigen::Quaterniond out = LimitOrientationStep(Ry(0.3), Ry(0.3), 0.1);
  EXPECT_NEAR(out.angularDistance(Ry(0.3)), 0.0, kTol);
}

TEST(LimitOrientationStepTest, ResultIsRenormalisedFrameAfterFrame) {
  // Fed back as the next `previous`, an unnormalised pass-through squares its norm error every frame.
  Eigen::Quaterniond previous(Eigen::Quaterniond::Identity().coeffs() * (1.0 + 1e-7));
  for (int frame = 0; frame < 1000; ++frame) {
    previous = LimitOrientationStep(previous, Rz(1e-4 * frame), 0.1);
  }
  EXPECT_NEAR(previous.norm(), 1.0, kTol);
  EXPECT_NEAR(previous.angularDistance(Rz(1e-4 * 999)), 0.0, kTol);
}

// ---- RateLimiterConfig ----

TEST(RateLimiterConfigTest, DefaultsAreUpstreamsAndValid) {
  const RateLimiterConfig config;
  EXPECT_EQ(config.max_linear_velocity, 0.25);
  EXPECT_EQ(config.max_angular_velocity, 1.5);
  EXPECT_EQ(config.max_joint_velocity, 1.5);
  EXPECT_TRUE(config.joint_velocity_overrides.empty());
  EXPECT_EQ(config.nominal_dt, 1.0 / 60.0);
  EXPECT_EQ(config.max_dt, 0.1);
  EXPECT_EQ(config.min_dt, 1e-4);
  EXPECT_FALSE(config.reject_linear_velocity.has_value());
  EXPECT_FALSE(config.reject_angular_velocity.has_value());
  EXPECT_FALSE(config.reject_joint_velocity.has_value());
  EXPECT_EQ(config.max_consecutive_rejections, 30);
  EXPECT_NO_THROW(config.Validate());
}

void ExpectInvalid(const RateLimiterConfig& config, const std::string& message) {
  EXPECT_THAT([&] { config.Validate(); }, ThrowsMessage<Error>(HasSubstr(message))) << message;
}

TEST(RateLimiterConfigTest, InvalidConfigsNameTheFieldAndValue) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ExpectInvalid({.max_linear_velocity = 0.0}, "max_linear_velocity must be finite and > 0, got 0");
  ExpectInvalid({.max_angular_velocity = -1.0}, "max_angular_velocity must be finite and > 0, got -1");
  ExpectInvalid({.max_joint_velocity = 0.0}, "max_joint_velocity must be finite and > 0, got 0");
  ExpectInvalid({.joint_velocity_overrides = {{"elbow", 0.0}}},
                "joint_velocity_overrides['elbow'] must be finite and > 0, got 0");
  ExpectInvalid({.min_dt = 0.0}, "min_dt must be finite and > 0, got 0");
  ExpectInvalid({.nominal_dt = 0.02, .min_dt = 0.05},
                "require min_dt <= nominal_dt <= max_dt, got min_dt 0.05, nominal_dt 0.02, max_dt 0.1");
  ExpectInvalid({.nominal_dt = 0.2, .max_dt = 0.1},
                "require min_dt <= nominal_dt <= max_dt, got min_dt 1e-04, nominal_dt 0.2, max_dt 0.1");
  ExpectInvalid({.reject_linear_velocity = 0.0}, "reject_linear_velocity must be finite and > 0, got 0");
  ExpectInvalid({.reject_linear_velocity = nan}, "reject_linear_velocity must be finite and > 0, got nan");
  ExpectInvalid({.max_linear_velocity = 0.25, .reject_linear_velocity = 0.1},
                "require reject_linear_velocity >= max_linear_velocity, got reject_linear_velocity 0.1 and "
                "max_linear_velocity 0.25");
  ExpectInvalid({.max_angular_velocity = 1.5, .reject_angular_velocity = 1.0},
                "require reject_angular_velocity >= max_angular_velocity, got reject_angular_velocity 1 and "
                "max_angular_velocity 1.5");
  ExpectInvalid({.max_joint_velocity = 1.5, .reject_joint_velocity = 1.0},
                "require reject_joint_velocity >= max_joint_velocity, got reject_joint_velocity 1 and "
                "max_joint_velocity 1.5");
  ExpectInvalid({.joint_velocity_overrides = {{"elbow", 5.0}}, .reject_joint_velocity = 4.0},
                "require reject_joint_velocity >= joint_velocity_overrides['elbow'], got reject_joint_velocity 4 "
                "and 5");
  ExpectInvalid({.max_consecutive_rejections = 0}, "max_consecutive_rejections must be unset or >= 1, got 0");
}

TEST(RateLimiterConfigTest, RejectThresholdsEqualToTheLimitsAreValid) {
  const RateLimiterConfig config{.reject_linear_velocity = 0.25,
                                 .reject_angular_velocity = 1.5,
                                 .reject_joint_velocity = 1.5,
                                 .max_consecutive_rejections = std::nullopt};
  EXPECT_NO_THROW(config.Validate());
}

TEST(RateLimiterConfigTest, NodesValidateAndNameThemselves) {
  EXPECT_THAT([] { EePoseRateLimiter("arm", {.max_linear_velocity = 0.0}); },
              ThrowsMessage<Error>(HasSubstr("EePoseRateLimiter(): node 'arm': max_linear_velocity must be finite")));
  EXPECT_THAT([] { JointRateLimiter("joints", kJoints, {.min_dt = -1.0}); },
              ThrowsMessage<Error>(HasSubstr("JointRateLimiter(): node 'joints': min_dt must be finite")));
}

// ---- EePoseRateLimiter (defaults) ----

TEST(EePoseRateLimiterTest, PortsAreOptionalSevenFloat32Poses) {
  EePoseRateLimiter limiter("limiter");
  EXPECT_EQ(limiter.kind(), "EePoseRateLimiter");
  ASSERT_EQ(limiter.inputs().size(), 1u);
  ASSERT_EQ(limiter.outputs().size(), 1u);
  for (const PortSpec* port : {&limiter.inputs()[0], &limiter.outputs()[0]}) {
    EXPECT_EQ(port->name, "ee_pose");
    EXPECT_TRUE(port->optional);  // the output too: absent before the first valid frame (a deviation)
    EXPECT_EQ(port->type.name(), "ee_pose");
    ASSERT_EQ(port->type.size(), 1u);
    EXPECT_EQ(port->type.slot(0).name(), "pose");
    EXPECT_EQ(port->type.slot(0).DescribeType(), "float32[7]");
  }
}

TEST(EePoseRateLimiterTest, FirstFramePassesThrough) {
  EeGraph graph;
  EXPECT_TRUE(PositionNear(graph.RunPresent(PoseValues({0.3, 0.1, 0.2}), 0), {0.3, 0.1, 0.2}, kFloat32Tol));
}

TEST(EePoseRateLimiterTest, SmallStepIsExact) {
  EeGraph graph;
  graph.Run(AtX(0.2), 0);
  EXPECT_TRUE(PositionNear(graph.RunPresent(AtX(0.201), kFrameNs), {0.201, 0, 0}, kFloat32Tol));
}

TEST(EePoseRateLimiterTest, LargeStepIsClamped) {
  EeGraph graph;
  graph.Run(AtX(0.0), 0);
  EXPECT_TRUE(PositionNear(graph.RunPresent(AtX(0.5), kFrameNs), {0.005, 0, 0}, kFloat32Tol));  // 0.25 m/s · 20 ms
}

TEST(EePoseRateLimiterTest, HeldTargetIsApproachedAtTheLimit) {
  EeGraph graph;
  double x = graph.RunPresent(AtX(0.0), 0).position.x();
  for (int frame = 1; frame <= 5; ++frame) {
    const double next = graph.RunPresent(AtX(0.5), frame * kFrameNs).position.x();
    // Upstream bounds the step by 0.005 + 1e-9; here both ends of the step are float32, so kFloat32Tol.
    EXPECT_LE(next - x, 0.005 + kFloat32Tol) << "frame " << frame;
    x = next;
  }
  EXPECT_NEAR(x, 0.025, kFloat32Tol);
}

TEST(EePoseRateLimiterTest, RotationIsClamped) {
  EeGraph graph;
  graph.Run(AtX(0.0), 0);
  const Pose out = graph.RunPresent(AtX(0.0, Rz(std::numbers::pi / 2)), kFrameNs);
  EXPECT_NEAR(out.orientation.angularDistance(Eigen::Quaterniond::Identity()), 0.03, kAngleTol);  // 1.5 rad/s · 20 ms
  EXPECT_NEAR(out.orientation.angularDistance(Rz(0.03)), 0.0, kFloat32Tol);
}

TEST(EePoseRateLimiterTest, StallIsBoundedByMaxDt) {
  EeGraph graph;
  graph.Run(AtX(0.0), 0);
  EXPECT_TRUE(PositionNear(graph.RunPresent(AtX(1.0), 5'000'000'000), {0.025, 0, 0}, kFloat32Tol));  // 0.25 · 0.1 s
}

TEST(EePoseRateLimiterTest, DroppedFrameHolds) {
  EeGraph graph;
  graph.Run(PoseValues({0.3, 0.1, 0.2}), 0);
  EXPECT_TRUE(PositionNear(graph.RunPresent({}, kFrameNs), {0.3, 0.1, 0.2}, kFloat32Tol));
}

TEST(EePoseRateLimiterTest, DroppedFrameDoesNotAdvanceTheTimeBaseline) {
  EeGraph graph;
  graph.Run(AtX(0.0), 0);
  graph.Run({}, kFrameNs);
  EXPECT_TRUE(PositionNear(graph.RunPresent(AtX(0.5), 2 * kFrameNs), {0.01, 0, 0}, kFloat32Tol));  // dt = 40 ms
}

TEST(EePoseRateLimiterTest, NonFinitePositionHolds) {
  EeGraph graph;
  graph.Run(PoseValues({0.3, 0.1, 0.2}), 0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(PositionNear(graph.RunPresent(PoseValues({nan, 0.1, 0.2}), kFrameNs), {0.3, 0.1, 0.2}, kFloat32Tol));
}

TEST(EePoseRateLimiterTest, ResetPassesTheNextFrameThrough) {
  EeGraph graph;
  graph.Run(PoseValues({0.3, 0.1, 0.2}), 0);
  EXPECT_TRUE(PositionNear(graph.RunPresent(PoseValues({0.4, 0.2, 0.1}), kFrameNs, /*reset=*/true), {0.4, 0.2, 0.1},
                           kFloat32Tol));
}

TEST(EePoseRateLimiterTest, ResetWithoutInputMakesTheOutputAbsent) {
  EeGraph graph;
  graph.Run(PoseValues({0.3, 0.1, 0.2}), 0);
  EXPECT_FALSE(graph.Run({}, kFrameNs, /*reset=*/true).has_value());
  EXPECT_TRUE(PositionNear(graph.RunPresent(AtX(0.9), 2 * kFrameNs), {0.9, 0, 0}, kFloat32Tol));
}

TEST(EePoseRateLimiterTest, DegenerateOrientationKeepsTheLastOne) {
  EeGraph graph;
  graph.Run(AtX(0.0, Ry(0.2)), 0);
  const Pose out = graph.RunPresent({0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, kFrameNs);
  EXPECT_NEAR(out.orientation.angularDistance(Ry(0.2)), 0.0, kFloat32Tol);
  EXPECT_TRUE(PositionNear(out, {0.005, 0, 0}, kFloat32Tol));  // the position is still limited
}

TEST(EePoseRateLimiterTest, OutputIsAbsentBeforeTheFirstValidFrame) {
  EeGraph graph;
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(graph.Run({}, 0).has_value());
  EXPECT_FALSE(graph.Run(PoseValues({inf, 0, 0}), kFrameNs).has_value());
  EXPECT_FALSE(graph.Run({0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, 2 * kFrameNs).has_value());  // nothing sane to latch
  // The first valid frame passes through unclamped, however far it is from anything seen before.
  EXPECT_TRUE(PositionNear(graph.RunPresent(AtX(0.9), 3 * kFrameNs), {0.9, 0, 0}, kFloat32Tol));
}

TEST(EePoseRateLimiterTest, EmittedQuaternionIsNormalised) {
  EeGraph graph;
  const Eigen::Quaterniond doubled(Ry(0.2).coeffs() * 2.0);
  const Pose out = graph.RunPresent(AtX(0.0, doubled), 0);
  EXPECT_NEAR(out.orientation.norm(), 1.0, kFloat32Tol);
  EXPECT_NEAR(out.orientation.angularDistance(Ry(0.2)), 0.0, kFloat32Tol);
}

TEST(EePoseRateLimiterTest, LongPassThroughStaysFiniteAndUnit) {
  // Upstream's renormalisation comment: without it, the pose overflows float32 in about 60 frames.
  EeGraph graph;
  Pose out{};
  for (int frame = 0; frame < 300; ++frame) out = graph.RunPresent(AtX(0.0, Rz(0.001 * frame)), frame * kFrameNs);
  EXPECT_NEAR(out.orientation.norm(), 1.0, kFloat32Tol);
  EXPECT_NEAR(out.orientation.angularDistance(Rz(0.299)), 0.0, kFloat32Tol);
}

TEST(EePoseRateLimiterTest, LimitsAreTunableAndTakeEffectAtTheNextFrame) {
  EeGraph graph;
  ParameterState& parameters = graph.parameters();
  EXPECT_EQ(std::get<double>(parameters.Get("max_linear_velocity")), 0.25);
  EXPECT_EQ(std::get<double>(parameters.Get("max_angular_velocity")), 1.5);
  EXPECT_THAT([&] { parameters.Get("reject_linear_velocity"); }, ThrowsMessage<Error>(HasSubstr("reject_linear")));
  graph.Run(AtX(0.0), 0);
  parameters.Set({{"max_linear_velocity", ParameterValue{0.5}}, {"max_angular_velocity", ParameterValue{3.0}}});
  const Pose out = graph.RunPresent(AtX(0.5, Rz(1.0)), kFrameNs);
  EXPECT_TRUE(PositionNear(out, {0.01, 0, 0}, kFloat32Tol));                                   // 0.5 m/s · 20 ms
  EXPECT_NEAR(out.orientation.angularDistance(Eigen::Quaterniond::Identity()), 0.06, kFloat32Tol);  // 3 rad/s
  EXPECT_THAT([&] { parameters.Set("max_linear_velocity", ParameterValue{0.0}); },
              ThrowsMessage<Error>(HasSubstr("max_linear_velocity")));
}

// ---- JointRateLimiter (defaults) ----

TEST(JointRateLimiterTest, ConstructionErrorsNameTheNode) {
  EXPECT_THAT([] { JointRateLimiter("joints", {}); },
              ThrowsMessage<Error>(HasSubstr("JointRateLimiter(): node 'joints': joint_names is empty")));
  EXPECT_THAT([] { JointRateLimiter("joints", kJoints, {.joint_velocity_overrides = {{"zz", 1.0}}}); },
              ThrowsMessage<Error>(HasSubstr("joint_velocity_overrides names 'zz', which is not one of the joints "
                                             "[shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll]")));
  EXPECT_THAT([] { JointRateLimiter("joints", {"a", "b", "a"}); },
              ThrowsMessage<Error>(HasSubstr("joint 'a' is listed twice in joint_names")));
}

TEST(JointRateLimiterTest, PortsAreOptionalNamedJointTargets) {
  JointRateLimiter limiter("limiter", kJoints);
  EXPECT_EQ(limiter.kind(), "JointRateLimiter");
  EXPECT_EQ(limiter.joint_names(), kJoints);
  for (const PortSpec* port : {&limiter.inputs()[0], &limiter.outputs()[0]}) {
    EXPECT_EQ(port->name, "joint_targets");
    EXPECT_TRUE(port->optional);
    EXPECT_TRUE(port->type.has_named_slots());
    EXPECT_EQ(port->type.SlotNames(), kJoints);
  }
}

TEST(JointRateLimiterTest, FirstFramePassesThrough) {
  JointGraph graph;
  EXPECT_THAT(graph.RunPresent({0.1, -0.5, 1.2, 0.0, 0.3}, 0), ElementsAre(0.1, -0.5, 1.2, 0.0, 0.3));
}

TEST(JointRateLimiterTest, SmallStepIsExact) {
  JointGraph graph;
  graph.Run(Filled(0.0), 0);
  EXPECT_THAT(graph.RunPresent(Filled(0.01), kFrameNs), ::testing::Each(0.01));
}

TEST(JointRateLimiterTest, EachJointIsClampedBothWays) {
  JointGraph graph;
  graph.Run(Filled(0.0), 0);
  ExpectAllNear(graph.RunPresent({2.0, -2.0, 2.0, -2.0, 2.0}, kFrameNs), {0.03, -0.03, 0.03, -0.03, 0.03}, kTol);
}

TEST(JointRateLimiterTest, OverrideAppliesToItsJointOnly) {
  JointGraph graph({.joint_velocity_overrides = {{"shoulder_lift", 0.5}}});
  graph.Run(Filled(0.0), 0);
  ExpectAllNear(graph.RunPresent(Filled(2.0), kFrameNs), {0.03, 0.01, 0.03, 0.03, 0.03}, kTol);
}

TEST(JointRateLimiterTest, DroppedFrameHolds) {
  JointGraph graph;
  graph.Run({0.1, 0.2, 0.3, 0.4, 0.5}, 0);
  EXPECT_THAT(graph.RunPresent({}, kFrameNs), ElementsAre(0.1, 0.2, 0.3, 0.4, 0.5));
}

TEST(JointRateLimiterTest, NonFiniteFrameHolds) {
  JointGraph graph;
  graph.Run({0.1, 0.2, 0.3, 0.4, 0.5}, 0);
  EXPECT_THAT(graph.RunPresent({0.1, std::nan(""), 0.3, 0.4, 0.5}, kFrameNs), ElementsAre(0.1, 0.2, 0.3, 0.4, 0.5));
}

TEST(JointRateLimiterTest, ResetPassesTheNextFrameThrough) {
  JointGraph graph;
  graph.Run(Filled(0.0), 0);
  EXPECT_THAT(graph.RunPresent({1.0, -1.0, 0.5, -0.5, 0.2}, kFrameNs, /*reset=*/true),
              ElementsAre(1.0, -1.0, 0.5, -0.5, 0.2));
}

TEST(JointRateLimiterTest, StallIsBoundedByMaxDt) {
  JointGraph graph;
  graph.Run(Filled(0.0), 0);
  ExpectAllNear(graph.RunPresent(Filled(3.0), 10'000'000'000), Filled(0.15), kTol);  // 1.5 · 0.1 s
}

TEST(JointRateLimiterTest, OutputIsAbsentBeforeTheFirstValidFrame) {
  JointGraph graph;
  EXPECT_FALSE(graph.Run({}, 0).has_value());
  EXPECT_FALSE(graph.Run({0.0, 0.0, std::nan(""), 0.0, 0.0}, kFrameNs).has_value());
  EXPECT_THAT(graph.RunPresent(Filled(1.0), 2 * kFrameNs), ::testing::Each(1.0));
  EXPECT_FALSE(graph.Run({}, 3 * kFrameNs, /*reset=*/true).has_value());
}

TEST(JointRateLimiterTest, LimitsAreTunableAndTakeEffectAtTheNextFrame) {
  JointGraph graph({.joint_velocity_overrides = {{"shoulder_lift", 0.5}}});
  ParameterState& parameters = graph.parameters();
  EXPECT_EQ(std::get<double>(parameters.Get("max_joint_velocity")), 1.5);
  EXPECT_EQ(std::get<double>(parameters.Get("max_joint_velocity.shoulder_lift")), 0.5);
  // Only overrides get a per-joint parameter.
  EXPECT_THAT([&] { parameters.Get("max_joint_velocity.elbow_flex"); },
              ThrowsMessage<Error>(HasSubstr("max_joint_velocity.elbow_flex")));
  graph.Run(Filled(0.0), 0);
  parameters.Set("max_joint_velocity", ParameterValue{3.0});
  // An override stays an override when the default is tuned.
  ExpectAllNear(graph.RunPresent(Filled(2.0), kFrameNs), {0.06, 0.01, 0.06, 0.06, 0.06}, kTol);
  parameters.Set("max_joint_velocity.shoulder_lift", ParameterValue{1.0});
  ExpectAllNear(graph.RunPresent(Filled(2.0), 2 * kFrameNs), {0.12, 0.03, 0.12, 0.12, 0.12}, kTol);
  EXPECT_THAT([&] { parameters.Set("max_joint_velocity", ParameterValue{-1.0}); },
              ThrowsMessage<Error>(HasSubstr("max_joint_velocity")));
}

TEST(JointRateLimiterTest, DropsInBehindJointStateRetargeter) {
  GraphBuilder builder;
  NodeHandle leader = builder.Add<JointStateRetargeter>("leader", JointStateRetargeterMode::kJoint,
                                                        JointStateRetargeterConfig{.device_joints = kJoints});
  NodeHandle limiter = builder.Add<JointRateLimiter>("limiter", kJoints);
  limiter.Connect({{"joint_targets", leader.Output("joint_targets")}});
  Graph graph = std::move(builder).Build(OutputCombiner({{"action", limiter.Output("joint_targets")}}));
  const LeafInputId joints = graph.FindLeafInput("leader", "joints");
  for (std::size_t i = 0; i < kJoints.size(); ++i) graph.leaf_input(joints).set_float(i, 0.0);
  graph.Compute(At(0));
  for (std::size_t i = 0; i < kJoints.size(); ++i) graph.leaf_input(joints).set_float(i, 1.0);
  graph.Compute(At(kFrameNs));
  EXPECT_NEAR(graph.output("action").float_at(0), 0.03, kTol);
}

// ---- EE anomaly rejection (max_lin 0.25, reject_lin 2.0, reject_ang 10.0) ----

RateLimiterConfig EeRejecting(std::optional<int> cap = 30) {
  return {.max_linear_velocity = 0.25,
          .reject_linear_velocity = 2.0,
          .reject_angular_velocity = 10.0,
          .max_consecutive_rejections = cap};
}

TEST(EePoseAnomalyTest, JumpIsRefused) {
  EeGraph graph(EeRejecting());
  graph.Run(AtX(0.0), 0);
  EXPECT_TRUE(PositionNear(graph.RunPresent(AtX(0.5), kFrameNs), {0, 0, 0}, kFloat32Tol));  // 0.5 > 2.0 · 0.02
}

TEST(EePoseAnomalyTest, OrientationFlipIsRefused) {
  EeGraph graph(EeRejecting());
  graph.Run(AtX(0.0), 0);
  const Pose out = graph.RunPresent(AtX(0.0, Rz(std::numbers::pi - 0.01)), kFrameNs);
  EXPECT_NEAR(out.orientation.angularDistance(Eigen::Quaterniond::Identity()), 0.0, kFloat32Tol);
}

TEST(EePoseAnomalyTest, ModerateJumpIsClampedNotRefused) {
  EeGraph graph(EeRejecting());
  graph.Run(AtX(0.0), 0);
  EXPECT_TRUE(PositionNear(graph.RunPresent(AtX(0.02), kFrameNs), {0.005, 0, 0}, kFloat32Tol));
}

TEST(EePoseAnomalyTest, GlitchIsRefusedAndTrackingResumes) {
  EeGraph graph(EeRejecting());
  graph.Run(AtX(0.1), 0);
  EXPECT_TRUE(PositionNear(graph.RunPresent(AtX(0.9), kFrameNs), {0.1, 0, 0}, kFloat32Tol));
  EXPECT_TRUE(PositionNear(graph.RunPresent(AtX(0.101), 2 * kFrameNs), {0.101, 0, 0}, kFloat32Tol));
}

TEST(EePoseAnomalyTest, CapReacceptsAPersistentTargetClamped) {
  EeGraph graph(EeRejecting(3));
  graph.Run(AtX(0.0), 0);
  for (int frame = 1; frame <= 3; ++frame) {
    EXPECT_TRUE(PositionNear(graph.RunPresent(AtX(0.5), frame * kFrameNs), {0, 0, 0}, kFloat32Tol)) << frame;
  }
  // Accepted, but clamped over the 80 ms since the last accepted frame (refused frames advance no baseline).
  const double x = graph.RunPresent(AtX(0.5), 4 * kFrameNs).position.x();
  EXPECT_GT(x, 0.0);
  EXPECT_LE(x, 0.025 + kFloat32Tol);
  EXPECT_NEAR(x, 0.02, kFloat32Tol);
}

TEST(EePoseAnomalyTest, WithoutACapAJumpIsRefusedForEver) {
  EeGraph graph(EeRejecting(std::nullopt));
  graph.Run(AtX(0.0), 0);
  for (int frame = 1; frame <= 99; ++frame) {
    ASSERT_TRUE(PositionNear(graph.RunPresent(AtX(0.5), frame * kFrameNs), {0, 0, 0}, kFloat32Tol)) << frame;
  }
}

TEST(EePoseAnomalyTest, ResetAfterARejectionPassesThrough) {
  EeGraph graph(EeRejecting());
  graph.Run(AtX(0.0), 0);
  graph.Run(AtX(0.9), kFrameNs);
  EXPECT_TRUE(PositionNear(graph.RunPresent(AtX(0.9), 2 * kFrameNs, /*reset=*/true), {0.9, 0, 0}, kFloat32Tol));
}

TEST(EePoseAnomalyTest, WithoutThresholdsAJumpIsOnlyClamped) {
  EeGraph graph({.max_linear_velocity = 0.25});
  graph.Run(AtX(0.0), 0);
  EXPECT_TRUE(PositionNear(graph.RunPresent(AtX(0.5), kFrameNs), {0.005, 0, 0}, kFloat32Tol));
}

TEST(EePoseAnomalyTest, RejectThresholdIsTunable) {
  EeGraph graph(EeRejecting());
  EXPECT_EQ(std::get<double>(graph.parameters().Get("reject_linear_velocity")), 2.0);
  EXPECT_EQ(std::get<double>(graph.parameters().Get("reject_angular_velocity")), 10.0);
  graph.Run(AtX(0.0), 0);
  graph.parameters().Set("reject_linear_velocity", ParameterValue{100.0});
  EXPECT_TRUE(PositionNear(graph.RunPresent(AtX(0.5), kFrameNs), {0.005, 0, 0}, kFloat32Tol));  // clamped, not held
}

// ---- Joint anomaly rejection (max 1.5, reject 15) ----

RateLimiterConfig JointRejecting(std::optional<int> cap = 30) {
  return {.max_joint_velocity = 1.5, .reject_joint_velocity = 15.0, .max_consecutive_rejections = cap};
}

TEST(JointAnomalyTest, JumpIsRefused) {
  JointGraph graph(JointRejecting());
  graph.Run(Filled(0.0), 0);
  EXPECT_THAT(graph.RunPresent(Filled(1.75), kFrameNs), ::testing::Each(0.0));  // 1.75 > 15 · 0.02
}

TEST(JointAnomalyTest, OneJointRefusesTheWholeFrame) {
  JointGraph graph(JointRejecting());
  graph.Run(Filled(0.0), 0);
  EXPECT_THAT(graph.RunPresent({0.0, 0.0, 1.75, 0.0, 0.0}, kFrameNs), ::testing::Each(0.0));
}

TEST(JointAnomalyTest, ModerateStepIsClampedNotRefused) {
  JointGraph graph(JointRejecting());
  graph.Run(Filled(0.0), 0);
  ExpectAllNear(graph.RunPresent(Filled(0.1), kFrameNs), Filled(0.03), kTol);
}

TEST(JointAnomalyTest, GlitchIsRefusedAndTrackingResumes) {
  JointGraph graph(JointRejecting());
  graph.Run(Filled(0.1), 0);
  EXPECT_THAT(graph.RunPresent(Filled(1.75), kFrameNs), ::testing::Each(0.1));
  EXPECT_THAT(graph.RunPresent(Filled(0.11), 2 * kFrameNs), ::testing::Each(0.11));
}

TEST(JointAnomalyTest, CapReacceptsAPersistentTargetClamped) {
  JointGraph graph(JointRejecting(2));
  graph.Run(Filled(0.0), 0);
  for (int frame = 1; frame <= 2; ++frame) {
    EXPECT_THAT(graph.RunPresent(Filled(1.75), frame * kFrameNs), ::testing::Each(0.0)) << frame;
  }
  const std::vector<double> out = graph.RunPresent(Filled(1.75), 3 * kFrameNs);
  EXPECT_GT(out[0], 0.0);
  EXPECT_LE(out[0], 0.15);
  ExpectAllNear(out, Filled(0.09), kTol);  // 1.5 · 60 ms
}

TEST(JointAnomalyTest, WithoutAThresholdAJumpIsOnlyClamped) {
  JointGraph graph({.max_joint_velocity = 1.5});
  graph.Run(Filled(0.0), 0);
  ExpectAllNear(graph.RunPresent(Filled(1.75), kFrameNs), Filled(0.03), kTol);
}

TEST(JointAnomalyTest, RejectThresholdIsTunable) {
  JointGraph graph(JointRejecting());
  EXPECT_EQ(std::get<double>(graph.parameters().Get("reject_joint_velocity")), 15.0);
  graph.Run(Filled(0.0), 0);
  graph.parameters().Set("reject_joint_velocity", ParameterValue{1000.0});
  ExpectAllNear(graph.RunPresent(Filled(1.75), kFrameNs), Filled(0.03), kTol);
}

}  // namespace
}  // namespace tb::retarget
