#include "sim/loop/xr_hand_stream.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

#include "retarget/core/error.h"
#include "retarget/graph/standard_groups.h"

namespace tb::loop {
namespace {

using devices::HandJoint;
using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kDegToRad = std::numbers::pi / 180.0;

// ---- the hand's geometry ----
//
// The hand frame is the right wrist joint's (OpenXR): +X toward the little finger, +Y out of the back of the hand,
// +Z toward the forearm; the wrist joint at its origin.

// Hand length (distal wrist crease to the tip of the middle finger) of an average adult: 0.19 m lies between the
// usual adult male (about 0.19-0.20 m) and female (about 0.17-0.18 m) means.
constexpr double kHandLength = 0.19;

// Segment lengths as fractions of hand length, Buchholz, Armstrong & Goldstein 1992 (Ergonomics 35(3):261-273,
// the segment-length coefficients of their Table): thumb metacarpal, proximal, distal; each finger's metacarpal,
// proximal, middle, distal phalanx (joint centre to joint centre, the last to the tip).
constexpr std::array<double, 3> kThumbBones = {0.251, 0.196, 0.158};
constexpr std::array<std::array<double, 4>, kPinchFingerCount> kFingerBones = {{
    {0.374, 0.265, 0.143, 0.097},  // index
    {0.373, 0.277, 0.170, 0.108},  // middle
    {0.336, 0.259, 0.165, 0.107},  // ring
    {0.295, 0.206, 0.117, 0.093},  // little
}};

// Where each finger's metacarpal starts (its CMC joint, m in the hand frame) and its fixed fan angle (about +Y,
// positive toward the little finger): the knuckles end up about 17 mm apart, the little finger's the most proximal.
constexpr std::array<std::array<double, 3>, kPinchFingerCount> kFingerCmc = {{
    {-0.011, 0.0, -0.014}, {-0.001, 0.0, -0.014}, {0.009, 0.0, -0.013}, {0.017, 0.0, -0.012}}};
constexpr std::array<double, kPinchFingerCount> kFingerFanDeg = {-5.0, 0.0, 5.0, 10.0};

// The thumb's CMC joint (the trapezium: radial and palmar of the finger bases, near the wrist) and its metacarpal's
// rest frame: turned 35 deg toward the radial side and rolled 70 deg about its own axis, so that its flexion axis
// moves the thumb across the palm and its abduction axis away from the palm (opposition needs both).
constexpr std::array<double, 3> kThumbCmc = {-0.020, -0.008, -0.010};
constexpr double kThumbRestYawDeg = 35.0;
constexpr double kThumbRestRollDeg = 70.0;

// OpenXR joint radii (m): plausible values for an adult hand, the wrist thickest, the tips thinnest.
constexpr double kPalmRadius = 0.025;
constexpr double kWristRadius = 0.022;
constexpr std::array<double, 4> kThumbRadii = {0.015, 0.011, 0.010, 0.009};           // metacarpal .. tip
constexpr std::array<double, 5> kFingerRadii = {0.013, 0.010, 0.009, 0.008, 0.007};  // metacarpal .. tip

Matrix3d RotX(double angle) { return Eigen::AngleAxisd(angle, Vector3d::UnitX()).toRotationMatrix(); }
Matrix3d RotY(double angle) { return Eigen::AngleAxisd(angle, Vector3d::UnitY()).toRotationMatrix(); }
Matrix3d RotZ(double angle) { return Eigen::AngleAxisd(angle, Vector3d::UnitZ()).toRotationMatrix(); }

// Flexion bends a bone (which points along its -Z) toward the palm (-Y): a turn about -X.
Matrix3d Flex(double angle) { return RotX(-angle); }
// Abduction toward the little finger (+X): a turn about -Y.
Matrix3d Abduct(double angle) { return RotY(-angle); }

const Vector3d kAlongBone(0.0, 0.0, -1.0);

struct HandFrames {
  std::array<Vector3d, devices::kHandJointCount> position;
  std::array<Matrix3d, devices::kHandJointCount> rotation;
};

constexpr std::size_t Index(HandJoint joint) { return static_cast<std::size_t>(joint); }

// The first OpenXR joint of finger f (its metacarpal): index 6, middle 11, ring 16, little 21.
constexpr std::size_t FirstJointOfFinger(std::size_t f) { return Index(HandJoint::kIndexMetacarpal) + 5 * f; }

// The right hand's joint frames in the hand frame for `angles`.
void ComputeHandFrames(const HandAngles& angles, HandFrames& out) {
  out.position[Index(HandJoint::kWrist)].setZero();
  out.rotation[Index(HandJoint::kWrist)].setIdentity();

  // Thumb: metacarpal (CMC), proximal (MCP), distal (IP), tip.
  Matrix3d r = RotY(kThumbRestYawDeg * kDegToRad) * RotZ(kThumbRestRollDeg * kDegToRad) *
               RotY(angles.thumb[1]) * Flex(angles.thumb[0]);
  Vector3d p(kThumbCmc[0], kThumbCmc[1], kThumbCmc[2]);
  const std::array<double, 2> thumb_flex = {angles.thumb[2], angles.thumb[3]};  // MCP, IP
  for (std::size_t k = 0; k < 4; ++k) {
    const std::size_t joint = Index(HandJoint::kThumbMetacarpal) + k;
    out.position[joint] = p;
    out.rotation[joint] = r;
    if (k == 3) break;
    p += r * (kAlongBone * kThumbBones[k] * kHandLength);
    if (k < 2) r = r * Flex(thumb_flex[k]);
  }

  // Fingers: metacarpal (CMC), proximal (MCP), intermediate (PIP), distal (DIP), tip.
  for (std::size_t f = 0; f < kPinchFingerCount; ++f) {
    const HandAngles::Finger& a = angles.fingers[f];
    const std::array<Matrix3d, 4> joint_turn = {Abduct(a.abduction) * Flex(a.mcp), Flex(a.pip),
                                                Flex(kDipPerPip * a.pip), Matrix3d::Identity()};
    r = Abduct(kFingerFanDeg[f] * kDegToRad);
    p = Vector3d(kFingerCmc[f][0], kFingerCmc[f][1], kFingerCmc[f][2]);
    for (std::size_t k = 0; k < 5; ++k) {
      const std::size_t joint = FirstJointOfFinger(f) + k;
      out.position[joint] = p;
      out.rotation[joint] = r;
      if (k == 4) break;
      p += r * (kAlongBone * kFingerBones[f][k] * kHandLength);
      r = r * joint_turn[k];
    }
    // The tip takes its distal bone's orientation (the loop's last turn is the identity).
  }

  // The palm: the middle of the middle finger's metacarpal, oriented as it.
  const std::size_t middle = FirstJointOfFinger(1);
  out.position[Index(HandJoint::kPalm)] = 0.5 * (out.position[middle] + out.position[middle + 1]);
  out.rotation[Index(HandJoint::kPalm)] = out.rotation[middle];
}

double JointRadius(std::size_t joint) {
  if (joint == Index(HandJoint::kPalm)) return kPalmRadius;
  if (joint == Index(HandJoint::kWrist)) return kWristRadius;
  if (joint < Index(HandJoint::kIndexMetacarpal)) return kThumbRadii[joint - Index(HandJoint::kThumbMetacarpal)];
  return kFingerRadii[(joint - Index(HandJoint::kIndexMetacarpal)) % 5];
}

Vector3d ThumbTip(const HandFrames& frames) { return frames.position[Index(HandJoint::kThumbTip)]; }
Vector3d FingerTip(const HandFrames& frames, std::size_t f) { return frames.position[FirstJointOfFinger(f) + 4]; }

// ---- the gestures ----

HandAngles OpenAngles() {
  HandAngles open;
  open.thumb = {0.0, 0.35, 0.15, 0.10};
  const std::array<double, kPinchFingerCount> spread_deg = {-5.0, 0.0, 4.0, 8.0};
  for (std::size_t f = 0; f < kPinchFingerCount; ++f) open.fingers[f] = {spread_deg[f] * kDegToRad, 0.10, 0.10};
  return open;
}

HandAngles FistAngles() {
  HandAngles fist;
  fist.thumb = {0.60, 0.50, 0.70, 0.60};  // over the middle phalanges of the index and middle fingers
  for (HandAngles::Finger& finger : fist.fingers) finger = {0.0, 1.50, 1.80};
  return fist;
}

// The pinch solve's unknowns: the thumb's four angles, then the finger's MCP and PIP flexion.
constexpr std::size_t kPinchUnknowns = 6;
using PinchVector = Eigen::Matrix<double, kPinchUnknowns, 1>;
constexpr std::array<double, kPinchUnknowns> kPinchLower = {-0.3, 0.0, 0.0, -0.2, -0.3, 0.0};
constexpr std::array<double, kPinchUnknowns> kPinchUpper = {1.3, 1.3, 1.1, 1.3, 1.6, 1.9};
// The solve's target and what the stream promises (the tips under 5 mm apart).
constexpr double kPinchSolveTolM = 1e-4;
constexpr double kPinchPromiseM = 5e-3;

HandAngles WithPinchUnknowns(HandAngles angles, std::size_t f, const PinchVector& q) {
  angles.thumb = {q[0], q[1], q[2], q[3]};
  angles.fingers[f].mcp = q[4];
  angles.fingers[f].pip = q[5];
  return angles;
}

Vector3d PinchGap(const HandAngles& base, std::size_t f, const PinchVector& q) {
  HandFrames frames;
  ComputeHandFrames(WithPinchUnknowns(base, f, q), frames);
  return FingerTip(frames, f) - ThumbTip(frames);
}

// The open hand with the thumb's and finger f's angles moved until their tips meet: Levenberg-Marquardt on the
// tip-to-tip vector from a start that already leans that way (the thumb opposes further for a further finger), the
// angles clamped to their ranges. Run once per gesture, at construction.
HandAngles SolvePinch(std::size_t f) {
  const HandAngles open = OpenAngles();
  const double reach = static_cast<double>(f);
  PinchVector q;
  q << 0.3 + 0.2 * reach, 0.6 + 0.1 * reach, 0.3, 0.3, 0.6 + 0.1 * reach, 0.6 + 0.1 * reach;
  constexpr int kMaxIterations = 200;
  constexpr double kDamping = 1e-4;  // m^2: keeps the steps short where the Jacobian is nearly singular
  constexpr double kStep = 1e-6;     // rad, the central differences' step
  Vector3d gap = PinchGap(open, f, q);
  for (int iteration = 0; iteration < kMaxIterations && gap.norm() > kPinchSolveTolM; ++iteration) {
    Eigen::Matrix<double, 3, kPinchUnknowns> jacobian;
    for (std::size_t i = 0; i < kPinchUnknowns; ++i) {
      PinchVector plus = q;
      PinchVector minus = q;
      plus[static_cast<Eigen::Index>(i)] += kStep;
      minus[static_cast<Eigen::Index>(i)] -= kStep;
      jacobian.col(static_cast<Eigen::Index>(i)) = (PinchGap(open, f, plus) - PinchGap(open, f, minus)) / (2 * kStep);
    }
    const Eigen::Matrix<double, kPinchUnknowns, kPinchUnknowns> normal =
        jacobian.transpose() * jacobian + kDamping * Eigen::Matrix<double, kPinchUnknowns, kPinchUnknowns>::Identity();
    q -= normal.ldlt().solve(jacobian.transpose() * gap);
    for (std::size_t i = 0; i < kPinchUnknowns; ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      q[k] = std::clamp(q[k], kPinchLower[i], kPinchUpper[i]);
    }
    gap = PinchGap(open, f, q);
  }
  TB_THROW_UNLESS(gap.norm() < kPinchPromiseM, "SyntheticHands: the pinch_", PinchFingerName(static_cast<PinchFinger>(f)),
                  " solve left the thumb and finger tips ", gap.norm() * 1e3, " mm apart; expected under ",
                  kPinchPromiseM * 1e3, " mm");
  return WithPinchUnknowns(open, f, q);
}

HandAngles Blend(const HandAngles& a, const HandAngles& b, double w) {
  const auto mix = [w](double x, double y) { return (1.0 - w) * x + w * y; };  // exactly x at 0, y at 1
  HandAngles out;
  for (std::size_t k = 0; k < out.thumb.size(); ++k) out.thumb[k] = mix(a.thumb[k], b.thumb[k]);
  for (std::size_t f = 0; f < kPinchFingerCount; ++f) {
    out.fingers[f] = {mix(a.fingers[f].abduction, b.fingers[f].abduction), mix(a.fingers[f].mcp, b.fingers[f].mcp),
                      mix(a.fingers[f].pip, b.fingers[f].pip)};
  }
  return out;
}

constexpr std::array<std::string_view, kHandGestureCount> kGestureNames = {
    "open", "fist", "pinch_index", "pinch_middle", "pinch_ring", "pinch_little", "wave"};

devices::XrPose ToPose(const Vector3d& p, const Matrix3d& r) {
  const Eigen::Quaterniond q(r);
  devices::XrPose pose;
  for (std::size_t k = 0; k < 3; ++k) pose.position[k] = static_cast<float>(p[static_cast<Eigen::Index>(k)]);
  pose.orientation_xyzw = {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z()),
                           static_cast<float>(q.w())};
  pose.valid = true;
  return pose;
}

Vector3d PositionOf(const devices::HandJointSample& joint) {
  return Vector3d(joint.pose.position[0], joint.pose.position[1], joint.pose.position[2]);
}

}  // namespace

std::string_view HandGestureName(HandGesture gesture) { return kGestureNames[static_cast<std::size_t>(gesture)]; }

HandGesture ParseHandGesture(std::string_view name) {
  for (std::size_t g = 0; g < kHandGestureCount; ++g) {
    if (kGestureNames[g] == name) return static_cast<HandGesture>(g);
  }
  TB_THROW("unknown hand gesture '", name, "'; expected one of ", FormatNameList(kGestureNames));
}

std::string_view PinchFingerName(PinchFinger finger) {
  constexpr std::array<std::string_view, kPinchFingerCount> kNames = {"index", "middle", "ring", "little"};
  return kNames[static_cast<std::size_t>(finger)];
}

bool IsPinch(HandGesture gesture) { return gesture >= HandGesture::kPinchIndex && gesture <= HandGesture::kPinchLittle; }

PinchFinger PinchedFinger(HandGesture gesture) {
  TB_DEMAND(IsPinch(gesture));
  return static_cast<PinchFinger>(static_cast<std::size_t>(gesture) - static_cast<std::size_t>(HandGesture::kPinchIndex));
}

std::vector<HandProgramStep> HandProgram(const std::vector<HandGesture>& gestures) {
  std::vector<HandProgramStep> program;
  for (HandGesture gesture : gestures) {
    HandProgramStep step{.gesture = gesture};
    if (gesture == HandGesture::kWave) step.hold_s = 2.5;  // with the transition, three 1 Hz periods
    program.push_back(step);
  }
  return program;
}

std::vector<HandProgramStep> DefaultHandProgram() {
  using enum HandGesture;
  return HandProgram({kOpen, kFist, kOpen, kPinchIndex, kOpen, kPinchMiddle, kOpen, kPinchRing, kOpen, kPinchLittle,
                      kOpen, kWave});
}

Eigen::Quaterniond DefaultRightWristOrientation() {
  // Columns: the wrist's +X (toward the little finger: down-forward), +Y (the back of the hand: right) and +Z
  // (toward the forearm: down-back) in the tracking frame.
  const double s = std::sqrt(0.5);
  Matrix3d r;
  r.col(1) = Vector3d(1.0, 0.0, 0.0);
  r.col(2) = Vector3d(0.0, -s, s);
  r.col(0) = r.col(1).cross(r.col(2));
  return Eigen::Quaterniond(r);
}

SyntheticHands::SyntheticHands(SyntheticHandsConfig config) : config_(std::move(config)) {
  TB_THROW_UNLESS(!config_.program.empty(), "SyntheticHands: the program has no steps");
  TB_THROW_UNLESS(std::isfinite(config_.wave_amplitude_deg) && config_.wave_amplitude_deg >= 0.0 &&
                      config_.wave_amplitude_deg <= 90.0,
                  "SyntheticHands: wave_amplitude_deg must be in [0, 90], got ", config_.wave_amplitude_deg);
  TB_THROW_UNLESS(std::isfinite(config_.wave_frequency_hz) && config_.wave_frequency_hz > 0.0,
                  "SyntheticHands: wave_frequency_hz must be > 0, got ", config_.wave_frequency_hz);
  TB_THROW_UNLESS(config_.right_wrist_position.allFinite(), "SyntheticHands: the wrist position is not finite");
  TB_THROW_UNLESS(config_.right_wrist_orientation.coeffs().allFinite() &&
                      config_.right_wrist_orientation.norm() > 1e-6,
                  "SyntheticHands: the wrist orientation must be a non-zero finite quaternion");
  config_.right_wrist_orientation.normalize();

  double t = 0.0;
  for (std::size_t i = 0; i < config_.program.size(); ++i) {
    const HandProgramStep& step = config_.program[i];
    TB_THROW_UNLESS(std::isfinite(step.hold_s) && std::isfinite(step.transition_s) && step.hold_s >= 0.0 &&
                        step.transition_s >= 0.0 && step.hold_s + step.transition_s > 0.0,
                    "SyntheticHands: program step ", i, " (", HandGestureName(step.gesture),
                    "): hold_s and transition_s must be >= 0 and not both 0, got ", step.hold_s, " and ",
                    step.transition_s);
    const HandProgramWindow window{step.gesture, t, t + step.transition_s, t + step.transition_s + step.hold_s};
    windows_.push_back(window);
    if (IsPinch(step.gesture)) pinch_holds_.push_back(window);
    t = window.end_s;
  }

  angles_[static_cast<std::size_t>(HandGesture::kOpen)] = OpenAngles();
  angles_[static_cast<std::size_t>(HandGesture::kFist)] = FistAngles();
  angles_[static_cast<std::size_t>(HandGesture::kWave)] = OpenAngles();
  for (std::size_t f = 0; f < kPinchFingerCount; ++f) {
    angles_[static_cast<std::size_t>(HandGesture::kPinchIndex) + f] = SolvePinch(f);
  }

  if (!config_.description.empty()) {
    description_ = config_.description;
  } else {
    description_ = config_.hands == TrackedHands::kBoth    ? "xr:hands"
                   : config_.hands == TrackedHands::kRight ? "xr:hand"
                                                           : "xr:hand_left";
  }
}

void SyntheticHands::Bind(retarget::Graph& graph) {
  const auto bind = [&](const std::string& input) {
    return BindXrLeaf(graph, description_, config_.node, input, retarget::HandInput(),
                      "a HandInput (a HandsSource's deviceio_hand_left/right)");
  };
  if (config_.hands != TrackedHands::kLeft) right_ = bind(config_.right_input);
  if (config_.hands != TrackedHands::kRight) left_ = bind(config_.left_input);
  bound_ = true;
}

HandProgramState SyntheticHands::StateAt(double t_s) const {
  HandProgramState state;
  // After the program: the last step's hold, the wave's phase frozen at the end.
  const double t = std::min(std::max(t_s, 0.0), duration_s());
  std::size_t step = 0;
  while (step + 1 < windows_.size() && t >= windows_[step].end_s) ++step;
  const HandProgramWindow& window = windows_[step];
  state.step = step;
  state.to = window.gesture;
  state.from = step == 0 ? window.gesture : windows_[step - 1].gesture;
  const double transition = window.hold_begin_s - window.begin_s;
  if (transition > 0.0 && t < window.hold_begin_s) {
    const double u = std::clamp((t - window.begin_s) / transition, 0.0, 1.0);
    state.blend = 0.5 * (1.0 - std::cos(std::numbers::pi * u));  // raised cosine: no step in the rate at either end
  }
  // The wave's weight in the blend ramps its amplitude in and out; its phase runs on the program clock, so the turn
  // is continuous wherever it starts.
  const double wave_weight = (state.to == HandGesture::kWave ? state.blend : 0.0) +
                             (state.from == HandGesture::kWave ? 1.0 - state.blend : 0.0);
  state.wave_rad = wave_weight * config_.wave_amplitude_deg * kDegToRad *
                   std::sin(2.0 * std::numbers::pi * config_.wave_frequency_hz * t);
  return state;
}

devices::HandSample SyntheticHands::Sample(std::int64_t t_ns, devices::Side side) const {
  const HandProgramState state = StateAt(static_cast<double>(t_ns) * 1e-9);
  HandFrames frames;
  ComputeHandFrames(Blend(angles(state.from), angles(state.to), state.blend), frames);
  // The hand frame in the tracking frame: the wrist pose, turned about the palm normal (the wrist's +Y) by the wave.
  const Matrix3d wrist = config_.right_wrist_orientation.toRotationMatrix() * RotY(state.wave_rad);
  // The left hand mirrors the right in the x = 0 plane: positions M p, rotations M R M (a proper rotation again).
  const Eigen::DiagonalMatrix<double, 3> mirror(-1.0, 1.0, 1.0);
  devices::HandSample sample;
  sample.present = true;
  sample.timestamp = {t_ns, t_ns, t_ns};
  for (std::size_t j = 0; j < devices::kHandJointCount; ++j) {
    Vector3d p = config_.right_wrist_position + wrist * frames.position[j];
    Matrix3d r = wrist * frames.rotation[j];
    if (side == devices::Side::kLeft) {
      p = mirror * p;
      r = mirror * r * mirror;
    }
    sample.joints[j].pose = ToPose(p, r);
    sample.joints[j].radius = static_cast<float>(JointRadius(j));
  }
  return sample;
}

double SyntheticHands::HumanPinchDistance(double t_s, devices::Side side, PinchFinger finger) const {
  const devices::HandSample hand = Sample(static_cast<std::int64_t>(std::llround(t_s * 1e9)), side);
  return (PositionOf(hand.joints[FirstJointOfFinger(static_cast<std::size_t>(finger)) + 4]) -
          PositionOf(hand[HandJoint::kThumbTip]))
      .norm();
}

bool SyntheticHands::Write(std::int64_t t_ns, retarget::Graph& graph) {
  TB_THROW_UNLESS(bound_, "SyntheticHands::Write(): Bind() first");
  if (config_.hands != TrackedHands::kLeft) WriteHandGroup(Sample(t_ns, devices::Side::kRight), graph.leaf_input(right_));
  if (config_.hands != TrackedHands::kRight) WriteHandGroup(Sample(t_ns, devices::Side::kLeft), graph.leaf_input(left_));
  return true;
}

}  // namespace tb::loop
