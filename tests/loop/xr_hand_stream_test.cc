// SyntheticHands (sim/loop/xr_hand_stream.h): the OpenXR joint conventions, a rigid hand, the gestures' promises
// (pinch tips together, open and fist), the wave's wrist turn, the left hand as the right's mirror, determinism, the
// program's timing, Bind and config errors, and the stream driving the real DexHandRetargeter on the LEAP Hand.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "retarget/core/error.h"
#include "retarget/dexhand/hand_frames.h"
#include "retarget/graph/standard_groups.h"
#include "retarget/pipeline/pipeline_file.h"
#include "sim/loop/xr_hand_stream.h"
#include "tests/support/repo.h"

namespace tb::loop {
namespace {

using devices::HandJoint;
using devices::HandSample;
using devices::Side;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using tb::testing::Repo;

// Positions are float32 of magnitude ~1.3 m (a few 1e-7 m of rounding each); orientations float32 quaternions.
constexpr double kFloatPositionTol = 2e-6;
constexpr double kFloatRotationTol = 2e-6;
// The joint's -Z and the bone toward the next joint agree to float rounding over a bone of ~2 cm.
constexpr double kAxisAlongBoneTol = 1e-4;
constexpr double kPinchTouchM = 5e-3;       // the stream's promise: a pinch's tips under 5 mm apart
constexpr double kPinchOthersApartM = 30e-3;  // and every other thumb-finger pair over 30 mm
constexpr double kOpenApartM = 30e-3;
constexpr double kFistTipToPalmM = 50e-3;    // each fingertip of the fist within 5 cm of the palm joint
constexpr double kWaveAmplitudeTolDeg = 0.5;  // the sampled peak of the turn (1 kHz samples of a 1 Hz sine)
// The wave's wrist-relative keypoints equal the open pose's to float32 rounding under a turned wrist.
constexpr double kWristRelativeTol = 1e-5;

constexpr std::int64_t Ns(double t_s) { return static_cast<std::int64_t>(t_s * 1e9 + 0.5); }

Vector3d Position(const HandSample& hand, std::size_t joint) {
  const auto& p = hand.joints[joint].pose.position;
  return Vector3d(p[0], p[1], p[2]);
}

Matrix3d Rotation(const HandSample& hand, std::size_t joint) {
  const auto& q = hand.joints[joint].pose.orientation_xyzw;
  return Eigen::Quaterniond(q[3], q[0], q[1], q[2]).toRotationMatrix();
}

double QuaternionNorm(const HandSample& hand, std::size_t joint) {
  const auto& q = hand.joints[joint].pose.orientation_xyzw;
  return std::sqrt(double(q[0]) * q[0] + double(q[1]) * q[1] + double(q[2]) * q[2] + double(q[3]) * q[3]);
}

constexpr std::size_t J(HandJoint joint) { return static_cast<std::size_t>(joint); }
constexpr std::size_t Tip(std::size_t finger) { return J(HandJoint::kIndexTip) + 5 * finger; }

// The bones: each chain's consecutive joints, thumb metacarpal -> tip and each finger's metacarpal -> tip.
std::vector<std::pair<std::size_t, std::size_t>> Bones() {
  std::vector<std::pair<std::size_t, std::size_t>> bones;
  for (std::size_t j = J(HandJoint::kThumbMetacarpal); j < J(HandJoint::kThumbTip); ++j) bones.emplace_back(j, j + 1);
  for (std::size_t f = 0; f < kPinchFingerCount; ++f) {
    for (std::size_t k = 0; k < 4; ++k) bones.emplace_back(J(HandJoint::kIndexMetacarpal) + 5 * f + k,
                                                           J(HandJoint::kIndexMetacarpal) + 5 * f + k + 1);
  }
  return bones;
}

// The middle of the hold of the first step of `gesture`.
double HoldMiddle(const SyntheticHands& hands, HandGesture gesture) {
  for (const HandProgramWindow& w : hands.windows()) {
    if (w.gesture == gesture) return 0.5 * (w.hold_begin_s + w.end_s);
  }
  ADD_FAILURE() << "no " << HandGestureName(gesture) << " step";
  return 0.0;
}

double ThumbToFinger(const HandSample& hand, std::size_t finger) {
  return (Position(hand, Tip(finger)) - Position(hand, J(HandJoint::kThumbTip))).norm();
}

SyntheticHands BothHands() {
  SyntheticHandsConfig config;
  config.hands = TrackedHands::kBoth;
  return SyntheticHands(config);
}

TEST(XrHandStreamTest, EveryJointIsAValidUnitPoseWithAPlausibleRadius) {
  const SyntheticHands hands = BothHands();
  for (double t = 0.0; t <= hands.duration_s() + 1.0; t += 0.05) {
    for (Side side : {Side::kLeft, Side::kRight}) {
      const HandSample hand = hands.Sample(Ns(t), side);
      ASSERT_TRUE(hand.present);
      EXPECT_EQ(hand.timestamp.sample_ns, Ns(t));
      for (std::size_t j = 0; j < devices::kHandJointCount; ++j) {
        EXPECT_TRUE(hand.joints[j].pose.valid);
        EXPECT_NEAR(QuaternionNorm(hand, j), 1.0, kFloatRotationTol) << "joint " << j << " t " << t;
        // A unit quaternion's matrix is a rotation; check the float round trip keeps it orthonormal, det +1.
        EXPECT_TRUE(dex::IsRotation(Rotation(hand, j), 10 * kFloatRotationTol)) << "joint " << j << " t " << t;
        EXPECT_GT(hand.joints[j].radius, 0.005f);
        EXPECT_LT(hand.joints[j].radius, 0.03f);
      }
    }
  }
}

// XR_EXT_hand_tracking's conventions in the open hand: -Z along the bone to the next joint, +Y out of the back of
// the hand (every finger joint's Y close to the wrist's in a flat hand, and the palm's Y the wrist's), +X = Y x Z
// toward the little finger on the right hand, toward the thumb on the left.
TEST(XrHandStreamTest, TheOpenHandFollowsTheOpenXrAxisConventions) {
  const SyntheticHands hands = BothHands();
  const double t = HoldMiddle(hands, HandGesture::kOpen);
  for (Side side : {Side::kLeft, Side::kRight}) {
    const HandSample hand = hands.Sample(Ns(t), side);
    for (const auto& [from, to] : Bones()) {
      const Vector3d along = (Position(hand, to) - Position(hand, from)).normalized();
      EXPECT_NEAR((-Rotation(hand, from).col(2)).dot(along), 1.0, kAxisAlongBoneTol)
          << SideName(side) << " joint " << from;
    }
    const Matrix3d wrist = Rotation(hand, J(HandJoint::kWrist));
    for (std::size_t j = J(HandJoint::kIndexMetacarpal); j < devices::kHandJointCount; ++j) {
      EXPECT_GT(Rotation(hand, j).col(1).dot(wrist.col(1)), std::cos(20.0 * std::numbers::pi / 180.0))
          << SideName(side) << " joint " << j;
    }
    // The wrist's -Z points toward the fingers.
    EXPECT_GT((Position(hand, J(HandJoint::kMiddleProximal)) - Position(hand, J(HandJoint::kWrist))).dot(-wrist.col(2)),
              0.05);
    const double across = (Position(hand, J(HandJoint::kLittleProximal)) -
                           Position(hand, J(HandJoint::kIndexProximal))).dot(wrist.col(0));
    EXPECT_GT(side == Side::kRight ? across : -across, 0.03) << SideName(side);
    // The palm joint: the middle of the middle metacarpal.
    EXPECT_LT((Position(hand, J(HandJoint::kPalm)) -
               0.5 * (Position(hand, J(HandJoint::kMiddleMetacarpal)) + Position(hand, J(HandJoint::kMiddleProximal))))
                  .norm(),
              kFloatPositionTol);
  }
}

TEST(XrHandStreamTest, TheBonesKeepTheirLengthsInEveryGestureAndTransition) {
  const SyntheticHands hands;
  const HandSample open = hands.Sample(0, Side::kRight);
  for (double t = 0.0; t <= hands.duration_s(); t += 0.02) {
    const HandSample hand = hands.Sample(Ns(t), Side::kRight);
    for (const auto& [from, to] : Bones()) {
      EXPECT_NEAR((Position(hand, to) - Position(hand, from)).norm(), (Position(open, to) - Position(open, from)).norm(),
                  kFloatPositionTol)
          << "joint " << from << " t " << t;
    }
  }
  // The metacarpals of the fingers are rigid in the hand: the knuckles stay put relative to the wrist.
  const HandSample fist = hands.Sample(Ns(HoldMiddle(hands, HandGesture::kFist)), Side::kRight);
  for (std::size_t f = 0; f < kPinchFingerCount; ++f) {
    const std::size_t mcp = J(HandJoint::kIndexProximal) + 5 * f;
    EXPECT_NEAR((Position(fist, mcp) - Position(fist, J(HandJoint::kWrist))).norm(),
                (Position(open, mcp) - Position(open, J(HandJoint::kWrist))).norm(), kFloatPositionTol);
  }
}

// Throughout every pinch hold, that finger's tip is within 5 mm of the thumb's and every other finger's beyond 30 mm.
TEST(XrHandStreamTest, PinchHoldsPutThatFingerTipOnTheThumbTipAndNoOther) {
  const SyntheticHands hands = BothHands();
  ASSERT_EQ(hands.pinch_holds().size(), 4u);
  for (const HandProgramWindow& hold : hands.pinch_holds()) {
    ASSERT_TRUE(IsPinch(hold.gesture));
    const PinchFinger pinched = PinchedFinger(hold.gesture);
    for (double t = hold.hold_begin_s; t < hold.end_s; t += 0.05) {
      for (Side side : {Side::kLeft, Side::kRight}) {
        for (std::size_t f = 0; f < kPinchFingerCount; ++f) {
          const double d = hands.HumanPinchDistance(t, side, static_cast<PinchFinger>(f));
          EXPECT_NEAR(d, ThumbToFinger(hands.Sample(Ns(t), side), f), kFloatPositionTol);
          if (static_cast<PinchFinger>(f) == pinched) {
            EXPECT_LT(d, kPinchTouchM) << HandGestureName(hold.gesture) << " t " << t;
          } else {
            EXPECT_GT(d, kPinchOthersApartM) << HandGestureName(hold.gesture) << " finger " << f << " t " << t;
          }
        }
      }
    }
  }
}

TEST(XrHandStreamTest, TheOpenHandKeepsTheThumbAwayAndTheFistCurlsTheTipsToThePalm) {
  const SyntheticHands hands;
  const HandSample open = hands.Sample(Ns(HoldMiddle(hands, HandGesture::kOpen)), Side::kRight);
  const HandSample fist = hands.Sample(Ns(HoldMiddle(hands, HandGesture::kFist)), Side::kRight);
  for (std::size_t f = 0; f < kPinchFingerCount; ++f) {
    EXPECT_GT(ThumbToFinger(open, f), kOpenApartM) << "finger " << f;
    const double open_reach = (Position(open, Tip(f)) - Position(open, J(HandJoint::kPalm))).norm();
    const double fist_reach = (Position(fist, Tip(f)) - Position(fist, J(HandJoint::kPalm))).norm();
    EXPECT_LT(fist_reach, kFistTipToPalmM) << "finger " << f;
    EXPECT_GT(open_reach, 2 * kFistTipToPalmM) << "finger " << f;
  }
}

// The wave turns the wrist about its palm normal by +-amplitude, the wrist joint fixed, and the keypoints in the
// wrist frame (what the dex retargeters see) stay the open hand's.
TEST(XrHandStreamTest, TheWaveTurnsTheWristByTheAmplitudeAndKeepsTheHandOpen) {
  SyntheticHandsConfig config;
  config.wave_amplitude_deg = 25.0;
  const SyntheticHands hands(config);
  const HandSample open = hands.Sample(Ns(HoldMiddle(hands, HandGesture::kOpen)), Side::kRight);
  const std::size_t wrist = J(HandJoint::kWrist);
  const Matrix3d open_wrist = Rotation(open, wrist);
  const HandProgramWindow& wave = hands.windows().back();
  ASSERT_EQ(wave.gesture, HandGesture::kWave);
  double widest_deg = 0.0;
  for (double t = wave.hold_begin_s; t < wave.end_s; t += 1e-3) {
    const HandSample hand = hands.Sample(Ns(t), Side::kRight);
    const Eigen::AngleAxisd turn(open_wrist.transpose() * Rotation(hand, wrist));
    const double turn_deg = turn.angle() * 180.0 / std::numbers::pi;
    if (turn_deg > 1.0) {
      EXPECT_NEAR(std::abs(turn.axis().dot(Vector3d::UnitY())), 1.0, 1e-4) << "not about the palm normal, t " << t;
    }
    widest_deg = std::max(widest_deg, turn_deg);
    EXPECT_LT((Position(hand, wrist) - Position(open, wrist)).norm(), kFloatPositionTol);
    for (std::size_t joint : dex::kOpenXrJointOfKeypoint) {
      const Vector3d local = dex::KeypointInBaseFrame(Position(hand, joint), Position(hand, wrist),
                                                      Rotation(hand, wrist), Matrix3d::Identity());
      const Vector3d open_local = dex::KeypointInBaseFrame(Position(open, joint), Position(open, wrist), open_wrist,
                                                           Matrix3d::Identity());
      EXPECT_LT((local - open_local).norm(), kWristRelativeTol) << "joint " << joint << " t " << t;
    }
  }
  EXPECT_NEAR(widest_deg, config.wave_amplitude_deg, kWaveAmplitudeTolDeg);
}

// The left hand is the right one mirrored in the tracking frame's x = 0 plane: p -> M p, R -> M R M.
TEST(XrHandStreamTest, TheLeftHandIsTheMirrorOfTheRight) {
  const SyntheticHands hands = BothHands();
  const Eigen::DiagonalMatrix<double, 3> mirror(-1.0, 1.0, 1.0);
  for (double t = 0.0; t <= hands.duration_s(); t += 0.1) {
    const HandSample left = hands.Sample(Ns(t), Side::kLeft);
    const HandSample right = hands.Sample(Ns(t), Side::kRight);
    for (std::size_t j = 0; j < devices::kHandJointCount; ++j) {
      EXPECT_LT((Position(left, j) - mirror * Position(right, j)).norm(), kFloatPositionTol) << "joint " << j;
      EXPECT_LT((Rotation(left, j) - mirror * Rotation(right, j) * mirror).cwiseAbs().maxCoeff(),
                10 * kFloatRotationTol)
          << "joint " << j;
      EXPECT_EQ(left.joints[j].radius, right.joints[j].radius);
    }
  }
}

TEST(XrHandStreamTest, TheStreamIsDeterministic) {
  const SyntheticHands a = BothHands();
  const SyntheticHands b = BothHands();
  for (double t = 0.0; t <= a.duration_s(); t += 0.37) {
    for (Side side : {Side::kLeft, Side::kRight}) {
      EXPECT_EQ(a.Sample(Ns(t), side), b.Sample(Ns(t), side));
      EXPECT_EQ(a.Sample(Ns(t), side), a.Sample(Ns(t), side));
    }
  }
}

// The default program's steps, the raised-cosine blend, and the last pose held after the end.
TEST(XrHandStreamTest, TheProgramBlendsBetweenGesturesAndHoldsTheLastPose) {
  const SyntheticHands hands;
  ASSERT_EQ(hands.windows().size(), 12u);
  EXPECT_EQ(hands.windows()[1].gesture, HandGesture::kFist);
  EXPECT_DOUBLE_EQ(hands.windows()[1].begin_s, 2.0);
  EXPECT_DOUBLE_EQ(hands.windows()[1].hold_begin_s, 2.5);
  EXPECT_DOUBLE_EQ(hands.windows()[1].end_s, 4.0);
  EXPECT_DOUBLE_EQ(hands.duration_s(), 25.0);  // 11 steps of 2 s and the 3 s wave
  EXPECT_EQ(hands.pinch_holds()[0].gesture, HandGesture::kPinchIndex);
  EXPECT_DOUBLE_EQ(hands.pinch_holds()[0].hold_begin_s, 6.5);

  const HandProgramState start = hands.StateAt(2.0);
  EXPECT_EQ(start.from, HandGesture::kOpen);
  EXPECT_EQ(start.to, HandGesture::kFist);
  EXPECT_DOUBLE_EQ(start.blend, 0.0);
  EXPECT_NEAR(hands.StateAt(2.25).blend, 0.5, 1e-12);    // half way through the raised cosine
  EXPECT_NEAR(hands.StateAt(2.125).blend, 0.5 * (1.0 - std::cos(std::numbers::pi / 4)), 1e-12);
  EXPECT_DOUBLE_EQ(hands.StateAt(3.0).blend, 1.0);
  EXPECT_EQ(hands.StateAt(3.0).step, 1u);
  // The start of a transition is the previous pose: no jump.
  EXPECT_EQ(hands.Sample(Ns(2.0), Side::kRight).joints, hands.Sample(Ns(1.999999999), Side::kRight).joints);
  EXPECT_EQ(hands.Sample(Ns(25.0), Side::kRight).joints, hands.Sample(Ns(40.0), Side::kRight).joints);
  EXPECT_EQ(hands.StateAt(40.0).step, 11u);
  EXPECT_EQ(hands.StateAt(0.0).wave_rad, 0.0);

  SyntheticHandsConfig short_program;
  short_program.program = HandProgram({HandGesture::kFist});
  const SyntheticHands fist(short_program);
  EXPECT_EQ(fist.Sample(0, Side::kRight).joints, hands.Sample(Ns(3.0), Side::kRight).joints);
}

TEST(XrHandStreamTest, GestureNamesParseAndUnknownOnesAreRefused) {
  for (std::size_t g = 0; g < kHandGestureCount; ++g) {
    const auto gesture = static_cast<HandGesture>(g);
    EXPECT_EQ(ParseHandGesture(HandGestureName(gesture)), gesture);
  }
  EXPECT_THAT([] { ParseHandGesture("thumbs_up"); },
              ThrowsMessage<Error>(HasSubstr("unknown hand gesture 'thumbs_up'; expected one of [open, fist, "
                                             "pinch_index, pinch_middle, pinch_ring, pinch_little, wave]")));
}

TEST(XrHandStreamTest, BadConfigsAreRefused) {
  SyntheticHandsConfig empty;
  empty.program.clear();
  EXPECT_THAT([&] { SyntheticHands{empty}; }, ThrowsMessage<Error>(HasSubstr("the program has no steps")));
  SyntheticHandsConfig zero;
  zero.program = {{HandGesture::kOpen, 1.0, 0.5}, {HandGesture::kFist, 0.0, 0.0}};
  EXPECT_THAT([&] { SyntheticHands{zero}; },
              ThrowsMessage<Error>(HasSubstr("program step 1 (fist): hold_s and transition_s must be >= 0")));
  SyntheticHandsConfig wave;
  wave.wave_amplitude_deg = 120.0;
  EXPECT_THAT([&] { SyntheticHands{wave}; }, ThrowsMessage<Error>(HasSubstr("wave_amplitude_deg must be in [0, 90]")));
}

constexpr const char* kHandsPipeline = R"(nodes:
  - {id: hands, kind: HandsSource}
outputs: {left: [hands, hand_left], right: [hands, hand_right]}
)";

TEST(XrHandStreamTest, WriteFeedsTheHandsSourceLeaves) {
  retarget::Graph graph = pipeline::ParsePipeline(kHandsPipeline, "hands.yaml");
  SyntheticHands both = BothHands();
  both.Bind(graph);
  EXPECT_EQ(both.description(), "xr:hands");
  const std::int64_t t = Ns(3.0);
  ASSERT_TRUE(both.Write(t, graph));
  graph.Compute({retarget::GraphTime{t, t}, false, retarget::ExecutionState::kRunning});
  for (const auto& [output, side] : {std::pair{"left", Side::kLeft}, std::pair{"right", Side::kRight}}) {
    const retarget::GroupBuffer& hand = graph.output(output);
    ASSERT_TRUE(hand.present());
    const HandSample expected = both.Sample(t, side);
    const auto positions = hand.array<float>(retarget::kHandJointPositions);
    for (std::size_t j = 0; j < devices::kHandJointCount; ++j) {
      for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(positions[3 * j + k], expected.joints[j].pose.position[k]);
    }
  }

  retarget::Graph right_only = pipeline::ParsePipeline(kHandsPipeline, "hands.yaml");
  SyntheticHands right;
  EXPECT_EQ(right.description(), "xr:hand");
  right.Bind(right_only);
  right.Write(t, right_only);
  right_only.Compute({retarget::GraphTime{t, t}, false, retarget::ExecutionState::kRunning});
  EXPECT_TRUE(right_only.output("right").present());
  EXPECT_FALSE(right_only.output("left").present());
}

TEST(XrHandStreamTest, BindNamesAMissingOrWrongTypedLeaf) {
  retarget::Graph graph = pipeline::ParsePipeline(kHandsPipeline, "hands.yaml");
  SyntheticHandsConfig renamed;
  renamed.node = "tracked_hands";
  SyntheticHands missing(renamed);
  EXPECT_THAT([&] { missing.Bind(graph); },
              ThrowsMessage<Error>(HasSubstr(
                  "xr:hand: the pipeline has no leaf input 'tracked_hands.deviceio_hand_right' to write a HandInput "
                  "(a HandsSource's deviceio_hand_left/right) into; its leaf inputs are "
                  "[hands.deviceio_hand_left, hands.deviceio_hand_right] (give --pipeline one made for xr:hand)")));
  SyntheticHands unbound;
  EXPECT_THAT([&] { unbound.Write(0, graph); }, ThrowsMessage<Error>(HasSubstr("Bind() first")));

  retarget::Graph controllers = pipeline::ParsePipeline(R"(nodes:
  - {id: controllers, kind: ControllersSource}
outputs: {right: [controllers, controller_right]}
)",
                                                        "controllers.yaml");
  SyntheticHandsConfig wrong;
  wrong.node = "controllers";
  wrong.right_input = "deviceio_controller_right";
  SyntheticHands wrong_type(wrong);
  EXPECT_THAT([&] { wrong_type.Bind(controllers); },
              ThrowsMessage<Error>(HasSubstr("xr:hand: leaf input 'controllers.deviceio_controller_right' is ")));
  EXPECT_THAT([&] { wrong_type.Bind(controllers); }, ThrowsMessage<Error>(HasSubstr("; expected a HandInput")));
}

// ---- end to end: the stream through the real DexHandRetargeter on the LEAP Hand ----

// The joint values (rad) of the LEAP's MCP flexion ("1", "5", "9") and PIP ("2", "6", "10") joints.
constexpr std::array<const char*, 6> kFlexJoints = {"1", "5", "9", "2", "6", "10"};
// The vector optimiser matches only the wrist -> fingertip vectors, so how a finger's flexion splits between its
// MCP and PIP joints is its choice. Measured (printed below): the fist flexes each joint by +0.33 rad ("5") to
// +1.68 rad ("6") more than the open hand, and each finger's MCP + PIP by +1.24 rad (index) to +2.00 rad (middle).
constexpr double kFistFlexMinRad = 0.25;
constexpr double kFistFingerFlexMinRad = 1.0;
// Measured: during the wave every LEAP joint stays within 3.5e-3 rad of the open hand's values.
constexpr double kWaveJointTolRad = 0.01;

TEST(XrHandStreamTest, DrivesTheLeapHandRetargeterFromOpenToFistAndThroughTheWave) {
  retarget::Graph graph = pipeline::LoadPipelineFile(Repo("scenes/pipelines/leap_hand_right_dex.yaml"));
  SyntheticHandsConfig config;
  config.program = HandProgram({HandGesture::kOpen, HandGesture::kFist, HandGesture::kOpen, HandGesture::kWave});
  SyntheticHands hands(config);
  hands.Bind(graph);
  const retarget::GroupType& joints_type = graph.output("hand_joints").type();
  const std::size_t joint_count = joints_type.size();
  auto values = [&] {
    std::vector<double> out;
    for (std::size_t i = 0; i < joint_count; ++i) out.push_back(graph.output("hand_joints").float_at(i));
    return out;
  };
  constexpr std::int64_t kTickNs = 10'000'000;  // 100 Hz
  std::vector<double> open;
  std::vector<double> fist;
  std::vector<double> open_again;  // before the wave, after the fist
  double widest_wave_deviation = 0.0;
  const HandProgramWindow& wave = hands.windows()[3];
  for (std::int64_t t = 0; t <= Ns(hands.duration_s()); t += kTickNs) {
    hands.Write(t, graph);
    graph.Compute({retarget::GraphTime{t, t}, false, retarget::ExecutionState::kRunning});
    const double t_s = static_cast<double>(t) * 1e-9;
    if (t == Ns(1.99)) open = values();
    if (t == Ns(3.99)) fist = values();
    if (t == Ns(5.99)) open_again = values();
    if (t_s >= wave.hold_begin_s) {
      ASSERT_EQ(open_again.size(), joint_count);
      const std::vector<double> now = values();
      for (std::size_t i = 0; i < joint_count; ++i) {
        widest_wave_deviation = std::max(widest_wave_deviation, std::abs(now[i] - open_again[i]));
      }
    }
  }
  ASSERT_EQ(open.size(), joint_count);
  ASSERT_EQ(fist.size(), joint_count);
  for (const char* name : kFlexJoints) {
    const std::size_t i = joints_type.SlotIndex(name);
    EXPECT_GT(fist[i] - open[i], kFistFlexMinRad) << "LEAP joint " << name << ": open " << open[i] << ", fist "
                                                   << fist[i];
    std::printf("LEAP joint %s: open %.3f rad, fist %.3f rad (+%.3f)\n", name, open[i], fist[i], fist[i] - open[i]);
  }
  for (std::size_t f = 0; f < 3; ++f) {  // index ("1", "2"), middle ("5", "6"), ring ("9", "10")
    const std::size_t mcp = joints_type.SlotIndex(kFlexJoints[f]);
    const std::size_t pip = joints_type.SlotIndex(kFlexJoints[f + 3]);
    EXPECT_GT(fist[mcp] + fist[pip] - open[mcp] - open[pip], kFistFingerFlexMinRad) << "LEAP finger " << f;
  }
  EXPECT_LT(widest_wave_deviation, kWaveJointTolRad);
  std::printf("wave: the widest LEAP joint deviation from the open hand %.2e rad\n", widest_wave_deviation);
}

}  // namespace
}  // namespace tb::loop
