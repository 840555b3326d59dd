// Se3AbsRetargeter, Se3RelRetargeter and SO101ClutchRetargeter, and the rotation helpers they share: upstream's
// worked examples and test scenarios (NVIDIA/IsaacTeleop@eb2cbd57:src/core/retargeting_engine_tests/python/
// test_so101_retargeters.py, test_retargeter_reset.py, test_se3_retargeter_pose_validity.py) and the edge cases
// teleopbench decides differently (documented in the node headers).

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"
#include "retarget/graph/parameter_state.h"
#include "retarget/nodes/rotations.h"
#include "retarget/nodes/se3_retargeters.h"
#include "retarget/nodes/so101_clutch_retargeter.h"
#include "tests/retarget/xr_test_util.h"

namespace tb::retarget {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using testing::AxisAngle;
using testing::ControllerSample;
using testing::MakeRig;
using testing::PoseOf;
using testing::RotationDistance;
using testing::RotationOf;
using testing::Running;
using testing::Rx;
using testing::Ry;
using testing::Rz;

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
// Double arithmetic round trips (upstream's own 1e-12 for its quaternion helpers).
constexpr double kExactTol = 1e-12;
// Outputs are float32, as upstream's: |values| <= ~10 round to ~1e-6 relative; upstream's tests compare at 1e-6.
constexpr double kFloat32Tol = 1e-6;

// ---------------------------------------------------------------------------------------------------------------
// Rotation helpers

// Which Shepperd branch a matrix takes, in QuaternionFromMatrix's order.
int ShepperdBranch(const Eigen::Matrix3d& m) {
  if (m.trace() > 0) return 0;
  if (m(0, 0) > m(1, 1) && m(0, 0) > m(2, 2)) return 1;
  if (m(1, 1) > m(2, 2)) return 2;
  return 3;
}

TEST(RotationsTest, ShepperdRoundTripsRandomRotationsThroughEveryBranch) {
  std::mt19937_64 rng(20260727);
  std::normal_distribution<double> gauss;
  std::array<int, 4> hits{};
  for (int i = 0; i < 2000; ++i) {
    Eigen::Quaterniond q(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
    q.normalize();
    const Eigen::Matrix3d m = q.toRotationMatrix();
    ++hits[static_cast<std::size_t>(ShepperdBranch(m))];
    const Eigen::Quaterniond back = QuaternionFromMatrix(m);
    EXPECT_LT((back.toRotationMatrix() - m).norm(), kExactTol) << "rotation " << i;
    EXPECT_NEAR(back.norm(), 1.0, kExactTol);
  }
  for (int branch = 0; branch < 4; ++branch) EXPECT_GT(hits[static_cast<std::size_t>(branch)], 100) << branch;
}

TEST(RotationsTest, HalfTurnsRoundTripAndTheBranchComponentIsPositive) {
  for (const Eigen::Vector3d& axis : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, 1)}) {
    const Eigen::Matrix3d m = AxisAngle(kPi, axis).toRotationMatrix();
    const Eigen::Quaterniond q = QuaternionFromMatrix(m);
    EXPECT_LT((q.toRotationMatrix() - m).norm(), kExactTol);
    EXPECT_NEAR(q.vec().dot(axis), 1.0, kExactTol);  // +axis, not -axis
  }
  // The trace > 0 branch has w > 0, so a small rotation keeps its sign.
  EXPECT_GT(QuaternionFromMatrix(Rz(0.3).toRotationMatrix()).w(), 0.0);
}

TEST(RotationsTest, IntrinsicXyzComposesOnTheRight) {
  const Eigen::Quaterniond q = QuaternionFromIntrinsicXyzDegrees(90, 0, 0);
  EXPECT_NEAR(q.x(), std::sqrt(0.5), kExactTol);
  EXPECT_NEAR(q.w(), std::sqrt(0.5), kExactTol);
  const Eigen::Quaterniond xyz = QuaternionFromIntrinsicXyzDegrees(10, 20, 30);
  const Eigen::Quaterniond expected = Rx(10 * kDeg) * Ry(20 * kDeg) * Rz(30 * kDeg);
  EXPECT_LT((xyz.coeffs() - expected.coeffs()).norm(), kExactTol);
}

TEST(RotationsTest, HeadingIsTheFirstIntrinsicZyxAngleIncludingAtGimbalLock) {
  EXPECT_NEAR(IntrinsicZyxYaw(Rz(0.7) * Ry(0.2) * Rx(-0.4)), 0.7, kExactTol);
  EXPECT_NEAR(IntrinsicZyxYaw(Rz(-2.5) * Ry(kPi / 2) * Rx(0.0)), -2.5, 1e-9);
}

TEST(RotationsTest, SlerpHalfwayAndRotationVectors) {
  const Eigen::Quaterniond mid = Slerp(Rz(0.2), Rz(1.0), 0.5);
  EXPECT_LT(RotationDistance(mid, Rz(0.6)), kExactTol);
  // The shorter arc whatever the sign of the second key.
  Eigen::Quaterniond flipped = Rz(1.0);
  flipped.coeffs() = -flipped.coeffs();
  EXPECT_LT(RotationDistance(Slerp(Rz(0.2), flipped, 0.5), Rz(0.6)), kExactTol);
  EXPECT_LT((RotationVector(AxisAngle(0.5, {1, 2, 3})) - 0.5 * Eigen::Vector3d(1, 2, 3).normalized()).norm(),
            kExactTol);
  EXPECT_LT(RotationVector(Eigen::Quaterniond::Identity()).norm(), kExactTol);
}

TEST(RotationsTest, UnusableQuaternionsAreRefused) {
  const std::array<float, 4> zero = {0, 0, 0, 0};
  const std::array<float, 4> nan = {std::numeric_limits<float>::quiet_NaN(), 0, 0, 1};
  const std::array<float, 4> scaled = {0, 0, 0, 7};
  EXPECT_FALSE(ReadQuaternion(zero).has_value());
  EXPECT_FALSE(ReadQuaternion(nan).has_value());
  ASSERT_TRUE(ReadQuaternion(scaled).has_value());
  EXPECT_NEAR(ReadQuaternion(scaled)->w(), 1.0, kExactTol);
}

TEST(RotationsTest, TransformsAreRowMajorWithTheTranslationInElements3_7And11) {
  // Every element distinct and exact in float32, so a transposed or shifted layout cannot pass.
  std::array<float, 16> row_major{};
  for (std::size_t i = 0; i < row_major.size(); ++i) row_major[i] = 0.5f * static_cast<float>(i);
  const Eigen::Matrix4d m = ReadTransform(row_major);
  EXPECT_EQ(m(0, 1), 0.5);
  EXPECT_EQ(m(1, 0), 2.0);
  EXPECT_EQ(m(0, 3), 1.5);  // the translation
  EXPECT_EQ(m(1, 3), 3.5);
  EXPECT_EQ(m(2, 3), 5.5);
  EXPECT_EQ(m(3, 3), 7.5);  // the bottom row is read too

  std::array<double, 16> doubles{};
  std::copy(row_major.begin(), row_major.end(), doubles.begin());
  EXPECT_EQ(ReadTransform(doubles), m);

  std::array<float, 16> written{};
  WriteTransform(m, written);
  EXPECT_EQ(written, row_major);

  const std::array<float, 12> short_span{};
  EXPECT_THAT([&] { ReadTransform(short_span); },
              ThrowsMessage<Error>(HasSubstr("ReadTransform(): a row-major 4x4 transform has 16 elements, got 12")));
  std::array<float, 9> short_out{};
  EXPECT_THAT([&] { WriteTransform(m, short_out); },
              ThrowsMessage<Error>(HasSubstr("WriteTransform(): a row-major 4x4 transform has 16 elements, got 9")));
}

// ---------------------------------------------------------------------------------------------------------------
// Se3AbsRetargeter

Se3RetargeterConfig ControllerRight() {
  Se3RetargeterConfig config;
  config.input_device = "controller_right";
  return config;
}

std::array<double, 7> AbsFrame(testing::NodeRig<Se3AbsRetargeter>& rig, const ControllerSample& sample,
                               bool reset = false) {
  testing::WriteController(rig.in("controller_right"), sample);
  rig.Run(Running(reset));
  return PoseOf(rig.out("ee_pose"));
}

void ExpectPose(const std::array<double, 7>& pose, const std::array<double, 7>& expected, double tol = kFloat32Tol) {
  for (std::size_t i = 0; i < 7; ++i) EXPECT_NEAR(pose[i], expected[i], tol) << "element " << i;
}

TEST(Se3AbsRetargeterTest, DefaultsKeepTheHeadingAndPointDown) {
  auto rig = MakeRig<Se3AbsRetargeter>(ControllerRight(), "ee");
  ExpectPose(AbsFrame(rig, {.grip_position = {0.1, 0.2, 0.3}}), {0.1, 0.2, 0.3, 1, 0, 0, 0});
  ExpectPose(AbsFrame(rig, {.grip_rotation = Rz(30 * kDeg)}), {0, 0, 0, 0.965926, 0.258819, 0, 0});
  ExpectPose(AbsFrame(rig, {.grip_rotation = Rx(30 * kDeg)}), {0, 0, 0, 1, 0, 0, 0});  // roll and pitch discarded
}

TEST(Se3AbsRetargeterTest, TheOffsetIsRotatedByTheBaseRotation) {
  Se3RetargeterConfig config = ControllerRight();
  config.zero_out_xy_rotation = false;
  config.target_offset_x = 0.1;
  auto rig = MakeRig<Se3AbsRetargeter>(config, "ee");
  ExpectPose(AbsFrame(rig, {.grip_rotation = Rz(90 * kDeg)}), {0, 0.1, 0, 0.5, 0.5, 0.5, 0.5});
}

TEST(Se3AbsRetargeterTest, LiveTunedOffsetsApplyAtTheNextFrame) {
  auto rig = MakeRig<Se3AbsRetargeter>(ControllerRight(), "ee");
  ParameterState& parameters = *rig.node().parameter_state();
  parameters.Set({{"rotation_offset_rpy", std::vector<double>{0, 0, 0}},
                  {"position_offset_xyz", std::vector<double>{0, 0, 0.5}},
                  {"zero_out_xy_rotation", false}});
  ExpectPose(AbsFrame(rig, {.grip_rotation = Rx(90 * kDeg)}), {0, -0.5, 0, 0.707107, 0, 0, 0.707107});
  EXPECT_FALSE(rig.node().config().zero_out_xy_rotation);
  EXPECT_THAT([&] { parameters.Set("rotation_offset_rpy", std::vector<double>{0, 0, 200}); },
              ThrowsMessage<Error>(HasSubstr("invalid value for parameter 'rotation_offset_rpy'")));
}

TEST(Se3AbsRetargeterTest, AHandUsesTheTipsWhereAskedAndAnAllInvalidHandGivesTheOrigin) {
  Se3RetargeterConfig config;  // hand_right
  config.use_wrist_position = false;
  auto rig = MakeRig<Se3AbsRetargeter>(config, "ee");
  GroupBuffer& hand = rig.in("hand_right");
  testing::WriteHand(hand, /*all_valid=*/true);
  testing::WriteHandJoint(hand, HandJoint::kThumbTip, {0.02, 0, 0});
  testing::WriteHandJoint(hand, HandJoint::kIndexTip, {0, 0.04, 0});
  rig.Run();
  const std::array<double, 7> pose = PoseOf(rig.out("ee_pose"));
  EXPECT_NEAR(pose[0], 0.01, kFloat32Tol);
  EXPECT_NEAR(pose[1], 0.02, kFloat32Tol);
  EXPECT_NEAR(pose[2], 0.0, kFloat32Tol);

  testing::WriteHand(rig.in("hand_right"), /*all_valid=*/false);
  testing::WriteHandJoint(rig.in("hand_right"), HandJoint::kWrist, {5, 5, 5}, Rz(1.0), /*valid=*/false);
  rig.Run();
  ExpectPose(PoseOf(rig.out("ee_pose")), {0, 0, 0, 1, 0, 0, 0});  // not held: upstream's origin pose
}

TEST(Se3AbsRetargeterTest, AbsentOrInvalidGripHoldsAndResetReturnsToTheOrigin) {
  auto rig = MakeRig<Se3AbsRetargeter>(ControllerRight(), "ee");
  const std::array<double, 7> held = AbsFrame(rig, {.grip_position = {1, 2, 3}, .grip_rotation = Rz(0.5)});
  rig.Run();  // absent
  ExpectPose(PoseOf(rig.out("ee_pose")), held, 0.0);
  ExpectPose(AbsFrame(rig, {.grip_position = {9, 9, 9}, .grip_valid = false}), held, 0.0);
  // A valid flag with a zero quaternion (upstream's regression #743) holds too.
  ControllerSample zero_quaternion{.grip_position = {9, 9, 9}};
  zero_quaternion.grip_rotation.coeffs().setZero();
  ExpectPose(AbsFrame(rig, zero_quaternion), held, 0.0);
  ExpectPose(AbsFrame(rig, {.grip_position = {0.1, 0.2, 0.3}}), {0.1, 0.2, 0.3, 1, 0, 0, 0});  // recovery

  rig.Run(Running(/*reset=*/true));  // reset with the input absent
  ExpectPose(PoseOf(rig.out("ee_pose")), {0, 0, 0, 0, 0, 0, 1}, 0.0);
}

TEST(Se3AbsRetargeterTest, AnUnknownInputDeviceIsRefused) {
  Se3RetargeterConfig config;
  config.input_device = "joystick";
  EXPECT_THAT([&] { Se3AbsRetargeter(config, "ee"); }, ThrowsMessage<Error>(HasSubstr("Unknown input device: joystick")));
  EXPECT_THAT([&] { Se3RelRetargeter(config, "ee"); }, ThrowsMessage<Error>(HasSubstr("Unknown input device: joystick")));
}

// ---------------------------------------------------------------------------------------------------------------
// Se3RelRetargeter

std::array<double, 6> RelFrame(testing::NodeRig<Se3RelRetargeter>& rig, std::optional<ControllerSample> sample,
                               bool reset = false) {
  if (sample) testing::WriteController(rig.in("controller_right"), *sample);
  rig.Run(Running(reset));
  std::array<double, 6> delta{};
  const std::span<const float> v = rig.out("ee_delta").array<float>(0);
  for (std::size_t i = 0; i < 6; ++i) delta[i] = static_cast<double>(v[i]);
  return delta;
}

ControllerSample AtX(double x, const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
  return {.grip_position = {x, 0, 0}, .grip_rotation = q};
}

TEST(Se3RelRetargeterTest, SmoothedScaledDeltasAndAGapSpannedByTheNextDelta) {
  auto rig = MakeRig<Se3RelRetargeter>(ControllerRight(), "delta");
  EXPECT_NEAR(RelFrame(rig, AtX(0.0))[0], 0.0, kFloat32Tol);  // the baseline
  EXPECT_NEAR(RelFrame(rig, AtX(0.01))[0], 0.05, kFloat32Tol);
  EXPECT_NEAR(RelFrame(rig, AtX(0.01))[0], 0.025, kFloat32Tol);
  EXPECT_NEAR(RelFrame(rig, AtX(0.02))[0], 0.0625, kFloat32Tol);
  EXPECT_EQ(RelFrame(rig, std::nullopt), (std::array<double, 6>{}));  // a dropped frame: zeros
  EXPECT_NEAR(RelFrame(rig, AtX(0.05))[0], 0.18125, kFloat32Tol);     // 0.5 * 0.03 + 0.5 * 0.00625, times 10
}

TEST(Se3RelRetargeterTest, RotationDeltasAndTheDeadband) {
  {
    auto rig = MakeRig<Se3RelRetargeter>(ControllerRight(), "delta");
    RelFrame(rig, AtX(0.0));
    EXPECT_NEAR(RelFrame(rig, AtX(0.0, Rz(0.1)))[5], 0.5, kFloat32Tol);
  }
  {
    auto rig = MakeRig<Se3RelRetargeter>(ControllerRight(), "delta");
    RelFrame(rig, AtX(0.0));
    EXPECT_EQ(RelFrame(rig, AtX(0.0015))[0], 0.0);  // smoothed 0.00075 m < 1 mm
  }
}

TEST(Se3RelRetargeterTest, ALostGripZeroesAndRebaselines) {
  auto rig = MakeRig<Se3RelRetargeter>(ControllerRight(), "delta");
  RelFrame(rig, AtX(0.0));
  RelFrame(rig, AtX(0.2));
  EXPECT_EQ(RelFrame(rig, ControllerSample{.grip_position = {5, 5, 5}, .grip_valid = false}),
            (std::array<double, 6>{}));
  EXPECT_EQ(RelFrame(rig, ControllerSample{.grip_position = {1, 1, 1}}), (std::array<double, 6>{}));  // baseline
  EXPECT_EQ(RelFrame(rig, ControllerSample{.grip_position = {1, 1, 1}}), (std::array<double, 6>{}));  // EMA cleared
}

TEST(Se3RelRetargeterTest, ResetClearsTheStateAndNoResetKeepsIt) {
  auto rig = MakeRig<Se3RelRetargeter>(ControllerRight(), "delta");
  RelFrame(rig, AtX(0.0));
  RelFrame(rig, AtX(0.1));
  EXPECT_EQ(RelFrame(rig, AtX(0.3), /*reset=*/true), (std::array<double, 6>{}));  // a new baseline
  EXPECT_NEAR(RelFrame(rig, AtX(0.31))[0], 0.05, kFloat32Tol);  // from 0.3, with the EMA cleared
  EXPECT_GT(RelFrame(rig, AtX(0.31))[0], 0.0);  // no reset: the EMA still decays from 0.005
}

TEST(Se3RelRetargeterTest, BadSmoothingIsRefused) {
  Se3RetargeterConfig config = ControllerRight();
  config.alpha_pos = 0.0;
  EXPECT_THAT([&] { Se3RelRetargeter(config, "delta"); },
              ThrowsMessage<Error>(HasSubstr("node 'delta': alpha_pos must be in (0, 1], got 0")));
}

// ---------------------------------------------------------------------------------------------------------------
// SO101ClutchRetargeter

Eigen::Matrix4d Home(const Eigen::Vector3d& position, const Eigen::Quaterniond& rotation = Eigen::Quaterniond::Identity()) {
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  t.topLeftCorner<3, 3>() = rotation.toRotationMatrix();
  t.topRightCorner<3, 1>() = position;
  return t;
}

struct Frame {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  double squeeze = 1.0;
  bool valid = true;
  bool present = true;
  std::optional<Eigen::Vector3d> measured;
  ExecutionState state = ExecutionState::kRunning;
  bool reset = false;
  std::optional<bool> permitted;
};

// upstream's test driver: frame(...) and engage(...) = a squeeze-0 frame, then the squeeze-1 frame.
class Clutch {
 public:
  explicit Clutch(SO101ClutchConfig config = {}) : rig_(MakeRig<SO101ClutchRetargeter>("clutch", std::move(config))) {}

  std::array<double, 7> Run(const Frame& f) {
    if (f.present) {
      testing::WriteController(rig_.in("controller_right"),
                               {.grip_position = f.position, .grip_rotation = f.rotation, .grip_valid = f.valid,
                                .aim_position = f.position, .aim_rotation = f.rotation, .aim_valid = f.valid,
                                .squeeze = f.squeeze});
    }
    if (f.measured) {
      Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
      t.topRightCorner<3, 1>() = *f.measured;
      std::span<float> m = rig_.in("measured_base_T_ee").mutable_array<float>(0);
      for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 4; ++c) m[static_cast<std::size_t>(4 * r + c)] = static_cast<float>(t(r, c));
      }
    }
    if (f.permitted) rig_.in("engage_permitted").set_bool(0, *f.permitted);
    rig_.Run({GraphTime{0, 0}, f.reset, f.state});
    return PoseOf(rig_.out("ee_pose"));
  }
  std::array<double, 7> At(const Eigen::Vector3d& p, const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
    return Run({.position = p, .rotation = q});
  }
  std::array<double, 7> Engage(Frame f) {
    Run({.position = f.position, .rotation = f.rotation, .squeeze = 0.0});
    return Run(f);
  }
  SO101ClutchRetargeter& node() { return rig_.node(); }

 private:
  testing::NodeRig<SO101ClutchRetargeter> rig_;
};

SO101ClutchConfig WithHome(const Eigen::Vector3d& p, const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
  SO101ClutchConfig config;
  config.home_base_T_ee = Home(p, q);
  return config;
}

void ExpectPosition(const std::array<double, 7>& pose, const Eigen::Vector3d& expected, double tol = kFloat32Tol) {
  EXPECT_NEAR(pose[0], expected.x(), tol);
  EXPECT_NEAR(pose[1], expected.y(), tol);
  EXPECT_NEAR(pose[2], expected.z(), tol);
}

TEST(SO101ClutchRetargeterTest, TheEngageFrameIsExactlyHome) {
  Clutch clutch(WithHome({0.1, 0.2, 0.3}));
  ExpectPosition(clutch.Engage({.position = {5, -3, 2}}), {0.1, 0.2, 0.3});
  Clutch rotated(WithHome({0, 0, 0}, Ry(60 * kDeg)));
  EXPECT_LT(RotationDistance(RotationOf(rotated.Engage({.rotation = Rx(36 * kDeg)})), Ry(60 * kDeg)), kFloat32Tol);
  Clutch idle(WithHome({0, 0, 0}, Rz(90 * kDeg)));
  ExpectPose(idle.Run({.squeeze = 0.0}), {0, 0, 0, 0, 0, 0.707107, 0.707107});
}

TEST(SO101ClutchRetargeterTest, PositionFollowsTheControllerFromTheLatch) {
  Clutch clutch(WithHome({1, 1, 1}));
  clutch.Engage({});
  ExpectPosition(clutch.At({0.3, -0.2, 0}), {1.3, 0.8, 1.0});
  Clutch far;
  far.Engage({.position = {10, 10, 10}});
  ExpectPosition(far.At({10.5, 10, 10}), {0.5, 0, 0});
}

TEST(SO101ClutchRetargeterTest, RotationIsABaseFrameDeltaAndIsNotScaled) {
  Clutch clutch(WithHome({0, 0, 0}, Rx(90 * kDeg)));
  clutch.Engage({});
  const Eigen::Quaterniond out = RotationOf(clutch.At({0, 0, 0}, Rz(90 * kDeg)));
  ExpectPose(clutch.At({0, 0, 0}, Rz(90 * kDeg)), {0, 0, 0, 0.5, 0.5, 0.5, 0.5});
  EXPECT_GT(RotationDistance(out, Rx(90 * kDeg) * Rz(90 * kDeg)), 1.0);  // not right-composed (2.449)

  Clutch origin;
  origin.Engage({.rotation = Rz(45 * kDeg)});
  EXPECT_LT(RotationDistance(RotationOf(origin.At({0, 0, 0}, Rz(45 * kDeg))), Eigen::Quaterniond::Identity()),
            kFloat32Tol);

  SO101ClutchConfig scaled;
  scaled.position_scale = 0.25;
  Clutch quarter(scaled);
  quarter.Engage({});
  EXPECT_LT(RotationDistance(RotationOf(quarter.At({0, 0, 0}, Ry(60 * kDeg))), Ry(60 * kDeg)), kFloat32Tol);
}

TEST(SO101ClutchRetargeterTest, ReClutchingContinuesFromTheLastCommand) {
  Clutch clutch;
  clutch.Engage({});
  ExpectPosition(clutch.At({1, 0, 0}), {1, 0, 0});
  ExpectPosition(clutch.Engage({.position = {5, 5, 5}}), {1, 0, 0});
  ExpectPosition(clutch.At({6, 5, 5}), {2, 0, 0});

  Clutch turned;
  turned.Engage({});
  turned.At({0, 0, 0}, Rz(90 * kDeg));
  EXPECT_LT(RotationDistance(RotationOf(turned.Engage({.rotation = Rx(60 * kDeg)})), Rz(90 * kDeg)), kFloat32Tol);

  Clutch away;
  away.Engage({});
  const std::array<double, 7> pose_a = away.At({0.4, 0.1, -0.2});
  for (int i = 0; i < 5; ++i) away.Run({.position = {7, 7, 7}, .squeeze = 0.0});
  ExpectPose(away.Engage({.position = {9, 9, 9}}), pose_a);
}

TEST(SO101ClutchRetargeterTest, EngagesOnlyWhileRunningAndSqueezedPastTheThreshold) {
  Clutch clutch;
  EXPECT_FALSE(clutch.node().is_engaged());  // before any frame
  clutch.Run({.position = {0, 0, 0}, .squeeze = 0.5});
  EXPECT_FALSE(clutch.node().is_engaged());  // strictly greater
  ExpectPosition(clutch.Run({.position = {1, 0, 0}, .squeeze = 0.51}), {0, 0, 0});
  EXPECT_TRUE(clutch.node().is_engaged());
  clutch.Run({.position = {1, 0, 0}, .squeeze = 0.0});
  EXPECT_FALSE(clutch.node().is_engaged());

  for (ExecutionState state : {ExecutionState::kStopped, ExecutionState::kPaused, ExecutionState::kUnknown}) {
    Clutch paused;
    ExpectPosition(paused.Run({.position = {1, 0, 0}, .state = state}), {0, 0, 0});
    EXPECT_FALSE(paused.node().is_engaged()) << ExecutionStateName(state);
  }

  Clutch stopped;
  stopped.At({0, 0, 0});
  stopped.At({1, 0, 0});
  stopped.Run({.position = {5, 0, 0}, .state = ExecutionState::kStopped});
  EXPECT_FALSE(stopped.node().is_engaged());
  ExpectPosition(stopped.At({5, 0, 0}), {1, 0, 0});  // re-latched where it was
}

TEST(SO101ClutchRetargeterTest, DroppedInvalidOrNonFiniteFramesReleaseAndHold) {
  Clutch clutch;
  clutch.At({0, 0, 0});
  const std::array<double, 7> held = clutch.At({0.5, 0, 0});
  ExpectPose(clutch.Run({.present = false}), held, 1e-9);
  EXPECT_FALSE(clutch.node().is_engaged());
  clutch.Engage({.position = {0.5, 0, 0}});
  ExpectPose(clutch.Run({.position = {9, 9, 9}, .valid = false}), held, 1e-9);
  EXPECT_FALSE(clutch.node().is_engaged());
  Frame zero_quaternion{.position = {9, 9, 9}};
  zero_quaternion.rotation.coeffs().setZero();
  ExpectPose(clutch.Run(zero_quaternion), held, 1e-9);
  EXPECT_FALSE(clutch.node().is_engaged());
  const double inf = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& bad : {Eigen::Vector3d(std::nan(""), 0, 0), Eigen::Vector3d(0, inf, 0),
                                     Eigen::Vector3d(0, 0, -inf)}) {
    const std::array<double, 7> pose = clutch.Run({.position = bad});
    ExpectPose(pose, held, 1e-9);
    EXPECT_FALSE(clutch.node().is_engaged());
  }
  ExpectPosition(clutch.Engage({.position = {5, 0, 0}}), {0.5, 0, 0});
  EXPECT_TRUE(clutch.node().last_commanded_position().allFinite());
}

TEST(SO101ClutchRetargeterTest, AnInvalidOrAbsentStretchReLatchesOnRecovery) {
  Clutch clutch;
  clutch.At({0, 0, 0});
  clutch.At({1, 0, 0});
  clutch.Run({.position = {1, 0, 0}, .squeeze = 0.0});
  clutch.Run({.position = {9, 0, 0}, .valid = false});
  EXPECT_FALSE(clutch.node().is_engaged());
  ExpectPosition(clutch.At({9, 0, 0}), {1, 0, 0});

  Clutch dropped;
  dropped.At({0, 0, 0});
  dropped.At({1, 0, 0});
  for (int i = 0; i < 3; ++i) dropped.Run({.present = false});
  ExpectPosition(dropped.At({9, 0, 0}), {1, 0, 0});
}

TEST(SO101ClutchRetargeterTest, TheMeasuredTranslationSeedsTheLatchButNotTheRotation) {
  Clutch clutch;
  clutch.Engage({});
  clutch.At({1, 0, 0});
  ExpectPosition(clutch.Engage({.position = {5, 5, 5}, .measured = Eigen::Vector3d(0.30, 0.05, 0.09)}),
                 {0.30, 0.05, 0.09});

  Clutch turned;
  turned.Engage({});
  turned.At({0, 0, 0}, Rz(90 * kDeg));
  turned.Run({.rotation = Rz(90 * kDeg), .squeeze = 0.0});
  const std::array<double, 7> pose =
      turned.Run({.rotation = Rz(90 * kDeg), .measured = Eigen::Vector3d(0.4, 0, 0)});
  ExpectPosition(pose, {0.4, 0, 0});
  EXPECT_LT(RotationDistance(RotationOf(pose), Rz(90 * kDeg)), kFloat32Tol);

  Clutch unmeasured;
  unmeasured.Engage({});
  unmeasured.At({1, 0, 0});
  ExpectPosition(unmeasured.Engage({.position = {5, 5, 5}}), {1, 0, 0});
  unmeasured.At({6, 5, 5});
  ExpectPosition(unmeasured.Engage({.position = {7, 5, 5}}), {2, 0, 0});

  // teleopbench: a non-finite measurement is not latched.
  Clutch nan_measured;
  nan_measured.Engage({});
  nan_measured.At({1, 0, 0});
  ExpectPosition(nan_measured.Engage({.position = {5, 5, 5}, .measured = Eigen::Vector3d(std::nan(""), 0, 0)}),
                 {1, 0, 0});
}

TEST(SO101ClutchRetargeterTest, PermissionIsReadOnlyOnTheLatchFrame) {
  Clutch clutch(WithHome({0.1, 0.2, 0.3}));
  ExpectPosition(clutch.Run({.position = {1, 0, 0}, .permitted = false}), {0.1, 0.2, 0.3});
  EXPECT_FALSE(clutch.node().is_engaged());
  ExpectPosition(clutch.Run({.position = {2, 0, 0}, .permitted = false}), {0.1, 0.2, 0.3});
  ExpectPosition(clutch.Run({.position = {3, 0, 0}, .permitted = true}), {0.1, 0.2, 0.3});  // latched at 3
  ExpectPosition(clutch.Run({.position = {3.5, 0, 0}, .permitted = false}), {0.6, 0.2, 0.3});  // revoking: no effect
}

TEST(SO101ClutchRetargeterTest, SetHomeReseedsAndReArms) {
  Clutch clutch;
  clutch.node().SetHomeBaseTEe(Home({0.22, 0, 0.12}, Rz(90 * kDeg)));
  const std::array<double, 7> idle = clutch.Run({.squeeze = 0.0});
  ExpectPosition(idle, {0.22, 0, 0.12});
  EXPECT_LT(RotationDistance(RotationOf(idle), Rz(90 * kDeg)), kFloat32Tol);

  Clutch engaged;
  engaged.Engage({});
  engaged.At({1, 0, 0});
  engaged.node().SetHomeBaseTEe(Home({5, 0, 0}));
  EXPECT_FALSE(engaged.node().is_engaged());
  ExpectPosition(engaged.At({1, 0, 0}), {5, 0, 0});
}

TEST(SO101ClutchRetargeterTest, ScaleShrinksTheTranslation) {
  SO101ClutchConfig config = WithHome({0.1, 0.2, 0.3});
  config.position_scale = 0.5;
  Clutch clutch(config);
  ExpectPosition(clutch.Engage({.position = {5, -3, 2}}), {0.1, 0.2, 0.3});
  ExpectPosition(clutch.At({5.4, -3, 2}), {0.3, 0.2, 0.3});
}

TEST(SO101ClutchRetargeterTest, AimModeIgnoresTheGripPosition) {
  SO101ClutchConfig config;
  config.controller_pose = ControllerPose::kAim;
  auto rig = MakeRig<SO101ClutchRetargeter>("clutch", config);
  auto frame = [&](const Eigen::Vector3d& grip, const Eigen::Vector3d& aim, double squeeze) {
    testing::WriteController(rig.in("controller_right"),
                             {.grip_position = grip, .aim_position = aim, .squeeze = squeeze});
    rig.Run();
    return PoseOf(rig.out("ee_pose"));
  };
  frame({0, 0, 0}, {0, 0, 0}, 1.0);
  ExpectPosition(frame({7, 7, 7}, {0.2, 0, 0}, 1.0), {0.2, 0, 0});
}

TEST(SO101ClutchRetargeterTest, ConfigurationErrorsNameTheRule) {
  auto make = [](SO101ClutchConfig config) { SO101ClutchRetargeter("clutch", std::move(config)); };
  for (double scale : {0.0, -1.0, std::numeric_limits<double>::infinity(), std::nan("")}) {
    SO101ClutchConfig config;
    config.position_scale = scale;
    EXPECT_THAT([&] { make(config); }, ThrowsMessage<Error>(HasSubstr("position_scale must be positive and finite")));
  }
  for (double threshold : {0.0, 0.5, 0.999}) {
    SO101ClutchConfig config;
    config.squeeze_threshold = threshold;
    Clutch clutch(config);
    clutch.At({0, 0, 0});
    EXPECT_TRUE(clutch.node().is_engaged()) << threshold;
  }
  for (double threshold : {std::nan(""), 1.0, 1.5, std::numeric_limits<double>::infinity(), -0.1,
                           -std::numeric_limits<double>::infinity()}) {
    SO101ClutchConfig config;
    config.squeeze_threshold = threshold;
    EXPECT_THAT([&] { make(config); }, ThrowsMessage<Error>(HasSubstr("squeeze_threshold must be finite and in [0, 1)")));
  }
  auto home_error = [&](const Eigen::Matrix4d& t, const char* rule) {
    SO101ClutchConfig config;
    config.home_base_T_ee = t;
    EXPECT_THAT([&] { make(config); }, ThrowsMessage<Error>(HasSubstr(rule)));
  };
  Eigen::Matrix4d doubled = Eigen::Matrix4d::Identity();
  doubled.topLeftCorner<3, 3>() *= 2.0;
  home_error(doubled, "orthonormal");
  Eigen::Matrix4d mirrored = Eigen::Matrix4d::Identity();
  mirrored(2, 2) = -1.0;
  home_error(mirrored, "proper rotation");
  Eigen::Matrix4d sheared = Eigen::Matrix4d::Identity();
  sheared(0, 1) = 0.2;
  home_error(sheared, "orthonormal");
  Eigen::Matrix4d nan_translation = Eigen::Matrix4d::Identity();
  nan_translation(0, 3) = std::nan("");
  home_error(nan_translation, "finite");
  home_error(Home({0.1, 0.2, 0.3}, Rz(0.4)).transpose(), "bottom row");
  Eigen::Matrix4d zero_rotation = Eigen::Matrix4d::Zero();
  zero_rotation(3, 3) = 1.0;
  home_error(zero_rotation, "orthonormal");

  Clutch clutch;
  EXPECT_THAT([&] { clutch.node().SetHomeBaseTEe(mirrored); },
              ThrowsMessage<Error>(HasSubstr("SetHomeBaseTEe(): node 'clutch': home_base_T_ee's rotation block must "
                                             "be a proper rotation")));
  EXPECT_THAT([] { ParseControllerPose("palm"); },
              ThrowsMessage<Error>(HasSubstr("controller_pose must be 'grip' or 'aim', got 'palm'.")));
}

TEST(SO101ClutchRetargeterTest, Float32AndFiveDecimalHomesAreAccepted) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> gauss;
  for (int i = 0; i < 200; ++i) {
    Eigen::Quaterniond q(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
    q.normalize();
    const Eigen::Matrix4d home = Home({0.1, 0.2, 0.3}, q);
    const Eigen::Matrix4d as_float = home.cast<float>().cast<double>();
    const Eigen::Matrix4d rounded = (home * 1e5).array().round() / 1e5;
    for (const Eigen::Matrix4d& t : {as_float, rounded}) {
      SO101ClutchConfig config;
      config.home_base_T_ee = t;
      Clutch clutch(config);
      ExpectPosition(clutch.Run({.squeeze = 0.0}), {0.1, 0.2, 0.3}, 1e-5);
    }
  }
}

TEST(SO101ClutchRetargeterTest, ResetReseedsAndMayLatchInTheSamePass) {
  const Eigen::Quaterniond rz90 = Rz(90 * kDeg);
  Clutch clutch(WithHome({0.1, 0.2, 0.3}, rz90));
  clutch.At({0, 0, 0});
  clutch.At({1, 0, 0});
  ExpectPosition(clutch.Run({.position = {9, 0, 0}, .reset = true}), {0.1, 0.2, 0.3});
  EXPECT_TRUE(clutch.node().is_engaged());

  Clutch idle(WithHome({0.1, 0.2, 0.3}, rz90));
  idle.At({0, 0, 0});
  idle.At({1, 0, 0});
  ExpectPose(idle.Run({.squeeze = 0.0, .reset = true}), {0.1, 0.2, 0.3, 0, 0, 0.7071068, 0.7071068});
  EXPECT_FALSE(idle.node().is_engaged());
  EXPECT_LT((idle.node().last_commanded_position() - Eigen::Vector3d(0.1, 0.2, 0.3)).norm(), kExactTol);

  Clutch rehomed;
  rehomed.node().SetHomeBaseTEe(Home({-0.4, 0.5, 0.6}, Rx(90 * kDeg)));
  rehomed.At({0, 0, 0});
  rehomed.At({1, 2, 3});
  ExpectPose(rehomed.Run({.squeeze = 0.0, .reset = true}), {-0.4, 0.5, 0.6, 0.7071068, 0, 0, 0.7071068});
}

TEST(SO101ClutchRetargeterTest, FiftyReClutchCyclesReturnExactlyToTheStart) {
  const Eigen::Vector3d start(0.1234567890123, -0.9876543210987, 0.5555555555555);
  const Eigen::Quaterniond seed = AxisAngle(0.123456789, {0.3, -0.2, 0.9});
  Clutch clutch(WithHome(start, seed));
  const Eigen::Vector3d delta = Eigen::Vector3d(kPi, std::exp(1.0), std::sqrt(2.0)) * 1e-3;
  for (int k = 0; k < 50; ++k) {
    const Eigen::Quaterniond q = AxisAngle(0.017 * (k + 1), {1, 2, 3});
    clutch.Run({.rotation = q, .squeeze = 0.0});
    clutch.Run({.rotation = q});
    clutch.Run({.position = delta, .rotation = AxisAngle(0.023 * (k + 1), {-2, 1, 0.5})});
    clutch.Run({.rotation = q});
  }
  EXPECT_EQ((clutch.node().last_commanded_position() - start).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_LT(RotationDistance(clutch.node().last_commanded_rotation(), seed), kExactTol);
}

}  // namespace
}  // namespace tb::retarget
