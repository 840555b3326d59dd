#pragma once

// The rate-limiting safety harness (NVIDIA/IsaacTeleop@eb2cbd57:src/python/isaacteleop/retargeters/rate_limiter.py):
// EePoseRateLimiter and JointRateLimiter bound the step per frame of a command stream without changing its
// contract, so either can be inserted between a producing retargeter and the action wiring.
//
// Both are three-band governors. Motion below the clamp limit passes untouched; faster motion is approached at the
// limit (max_*_velocity · dt from the last *emitted* command); and, when the reject_* thresholds are set, a frame
// whose *input* moved faster than the threshold since the last *accepted input* is refused outright (the last
// command is held). After max_consecutive_rejections refused frames in a row the input is taken as a persistent
// new target and accepted again, still clamped, so a real jump cannot freeze the follower for ever.
//
// Per frame:
//   - a reset clears the baseline; the frame is then processed as the first one;
//   - an absent or non-finite input holds the last command and does not advance the time baseline;
//   - the first valid frame after construction or a reset passes through unclamped and latches the baseline;
//   - dt is ClampedDt() of context.graph_time.real_time_ns since the last accepted frame.
//
// Deviation from upstream, on purpose: before the first valid frame the output is ABSENT (both outputs are declared
// optional). Upstream declares a required output and leaves it unset, so the first downstream read raises. A
// consumer therefore needs an optional input (or a node that holds) to sit behind a limiter.
//
// Live tuning: the clamp limits and the reject thresholds are tunable parameters, bounded to > 0. The cross-field
// rules of RateLimiterConfig::Validate() (a reject threshold at least its clamp limit, reject_joint_velocity at least
// every override) are checked at construction only. Breaking one live only makes the limiter stricter (motion
// between the reject threshold and the clamp limit is refused instead of clamped), never looser.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "retarget/graph/node.h"

namespace tb::retarget {

/// Limits and dt handling shared by both limiters. Velocities are in m/s or rad/s, times in seconds.
struct RateLimiterConfig {
  double max_linear_velocity = 0.25;   ///< EE limiter: position speed limit (m/s)
  double max_angular_velocity = 1.5;   ///< EE limiter: geodesic angular speed limit (rad/s)
  double max_joint_velocity = 1.5;     ///< joint limiter: per-joint limit (rad/s or m/s) unless overridden
  std::map<std::string, double> joint_velocity_overrides;  ///< joint limiter: joint name -> its own limit
  double nominal_dt = 1.0 / 60.0;      ///< dt when there is no usable previous stamp (s)
  double max_dt = 0.1;                 ///< upper clamp on dt, so a stall does not authorise a huge step (s)
  double min_dt = 1e-4;                ///< lower clamp on dt (s)
  std::optional<double> reject_linear_velocity;   ///< EE limiter: input speed above which a frame is refused
  std::optional<double> reject_angular_velocity;  ///< EE limiter: input angular speed above which a frame is refused
  std::optional<double> reject_joint_velocity;    ///< joint limiter: any joint above it refuses the whole frame
  /// Refused frames in a row after which the input is accepted again (clamped); std::nullopt refuses for ever.
  std::optional<int> max_consecutive_rejections = 30;

  /// Checks every rule: the three max velocities and the three dts finite and > 0; each override finite and > 0;
  /// min_dt <= nominal_dt <= max_dt; each set reject threshold finite, > 0 and >= its clamp limit;
  /// reject_joint_velocity >= every override; max_consecutive_rejections unset or >= 1.
  /// @throws std::exception naming the field and its value on the first rule broken.
  void Validate() const;
};

/// The frame period in seconds between two real_time_ns stamps: config.nominal_dt if there is no previous stamp or
/// the clock did not advance, else the delta clamped to [config.min_dt, config.max_dt].
double ClampedDt(std::optional<std::int64_t> prev_ns, std::int64_t now_ns, const RateLimiterConfig& config);

/// The point at most `max_step` (m) from `previous` on the straight line toward `target`; `target` itself when it
/// is within reach.
Eigen::Vector3d LimitPositionStep(const Eigen::Vector3d& previous, const Eigen::Vector3d& target, double max_step);

/// The orientation at most `max_angle` (rad) from `previous` along the shortest arc toward `target`; both are unit
/// quaternions. When `target` is within reach the result is `target` on the hemisphere of `previous` (so emitted
/// quaternions never flip sign). The result is renormalised, since it becomes the next frame's `previous`; if that
/// fails, `previous` is returned.
Eigen::Quaterniond LimitOrientationStep(const Eigen::Quaterniond& previous, const Eigen::Quaterniond& target,
                                        double max_angle);

namespace internal {

/// The baseline both limiters keep apart from their poses or targets: whether a first frame has latched, the stamp
/// of the last accepted frame, and the run of refused frames. The reset, dt and reject-or-give-up rules of the
/// header comment live here, so the two nodes cannot drift apart. Never allocates.
class RateLimiterLatch {
 public:
  /// Whether a first valid frame has latched since construction or the last reset; the owner's last-command state
  /// is meaningful only then.
  bool latched() const { return latched_; }

  /// The start of every frame of both limiters: on context.reset, forgets the baseline, so that the next valid frame
  /// latches as the first one; then whether `input` is present. An absent input is a dropped frame: the owner
  /// updates nothing and emits its last command.
  bool BeginFrame(const ComputeContext& context, const GroupBuffer& input);

  /// The first valid frame, at now_ns, becomes the baseline.
  void Latch(std::int64_t now_ns);

  /// ClampedDt() of now_ns since the last accepted frame.
  double Dt(std::int64_t now_ns, const RateLimiterConfig& config) const;

  /// Whether to refuse this frame: true for an anomalous frame until `cap` of them came in a row (for ever when
  /// cap is unset). False for a sane frame, or when the cap trips; either way the run starts again.
  bool ShouldReject(bool anomalous, const std::optional<int>& cap);

  /// A frame at now_ns was accepted (clamped or not): it is the time baseline from now on.
  void Accept(std::int64_t now_ns) { last_time_ns_ = now_ns; }

 private:
  bool latched_ = false;
  std::optional<std::int64_t> last_time_ns_;
  std::int64_t rejections_ = 0;  // 64-bit: with no cap it counts for as long as the anomaly lasts
};

}  // namespace internal

/// Bounds the linear and angular velocity of an absolute 7-D end-effector pose.
///
/// Input "ee_pose" (optional) and output "ee_pose" (optional, see the header comment): group "ee_pose" with one
/// float32 array "pose" (7,) = [x, y, z, qx, qy, qz, qw] (scalar last, as upstream). The emitted quaternion is
/// normalised. A non-finite position counts as an absent frame. A degenerate orientation (norm < 1e-6 or
/// non-finite) cannot latch a first frame (the output stays absent); later it keeps the last orientation while the
/// position is still limited.
///
/// Parameters: "max_linear_velocity", "max_angular_velocity", and "reject_linear_velocity" /
/// "reject_angular_velocity" when the config sets them.
class EePoseRateLimiter final : public Node {
 public:
  static constexpr std::string_view kKind = "EePoseRateLimiter";
  static constexpr std::string_view kEePoseInput = "ee_pose";
  static constexpr std::string_view kEePoseOutput = "ee_pose";

  /// @throws std::exception naming the node if `config` is invalid (see RateLimiterConfig::Validate).
  EePoseRateLimiter(std::string name, RateLimiterConfig config = {});

  std::string_view kind() const override { return kKind; }

  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) override;

 private:
  bool IsAnomalous(const Eigen::Vector3d& position, const std::optional<Eigen::Quaterniond>& orientation,
                   double dt) const;
  /// A present input at now_ns: latches the first valid one, refuses an anomalous one, or steps toward it. Returning
  /// without a change holds the last command.
  void Update(const GroupBuffer& input, std::int64_t now_ns);
  void EmitLast(GroupBuffer& output) const;

  // Limits are written by the parameter sync functions, on the compute thread.
  RateLimiterConfig config_;

  internal::RateLimiterLatch latch_;  // the fields below are meaningful only when latch_.latched()
  Eigen::Vector3d last_position_ = Eigen::Vector3d::Zero();           // last emitted
  Eigen::Quaterniond last_orientation_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d last_input_position_ = Eigen::Vector3d::Zero();     // last accepted input
  Eigen::Quaterniond last_input_orientation_ = Eigen::Quaterniond::Identity();
};

/// Bounds the per-joint velocity of a named joint-target group.
///
/// Input "joint_targets" (optional) and output "joint_targets" (optional, see the header comment): a named scalar
/// group "joint_targets" of `joint_names`, in order, so it drops in behind JointStateRetargeter's joint mode. Each
/// joint moves at most limit · dt per frame, where limit is its override, else max_joint_velocity. A frame with any
/// non-finite joint counts as absent. With reject_joint_velocity set, one joint over it refuses the whole frame
/// (joints move together: the sane joints of an insane frame still make an insane configuration).
///
/// Parameters: "max_joint_velocity", "max_joint_velocity.<joint>" for each override, and "reject_joint_velocity"
/// when the config sets it. An override stays an override: tuning max_joint_velocity does not change it.
class JointRateLimiter final : public Node {
 public:
  static constexpr std::string_view kKind = "JointRateLimiter";
  static constexpr std::string_view kJointTargetsInput = "joint_targets";
  static constexpr std::string_view kJointTargetsOutput = "joint_targets";

  /// @throws std::exception naming the node if `joint_names` is empty or repeats a name, an override names an
  /// unknown joint (listing the joints), or `config` is invalid (see RateLimiterConfig::Validate).
  JointRateLimiter(std::string name, std::vector<std::string> joint_names, RateLimiterConfig config = {});

  std::string_view kind() const override { return kKind; }
  const std::vector<std::string>& joint_names() const { return joint_names_; }

  void Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) override;

 private:
  /// As EePoseRateLimiter::Update.
  void Update(const GroupBuffer& input, std::int64_t now_ns);
  void EmitLast(GroupBuffer& output) const;

  std::vector<std::string> joint_names_;
  RateLimiterConfig config_;  // limits are written by the parameter sync functions, on the compute thread
  std::vector<double> limits_;        // per joint: its override, else config_.max_joint_velocity
  std::vector<char> has_override_;    // per joint

  internal::RateLimiterLatch latch_;  // the two fields below are meaningful only when latch_.latched()
  std::vector<double> last_targets_;        // last emitted
  std::vector<double> last_input_targets_;  // last accepted input
  std::vector<double> scratch_;             // this frame's input, sized at construction so Compute never allocates
};

}  // namespace tb::retarget
