#include "retarget/nodes/rate_limiters.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <span>
#include <utility>

#include "retarget/core/error.h"
#include "retarget/graph/parameter_state.h"
#include "retarget/nodes/rotations.h"  // kMinQuaternionNorm, ReadQuaternion, WritePose

namespace tb::retarget {
namespace {

// Below this relative angle (rad) the rotation axis is numerically meaningless, and the step is within any sane
// limit anyway, so the target is taken as is.
constexpr double kMinAngle = 1e-9;
// The lower bound of every tunable limit: ParameterSpec bounds are inclusive, and a limit must be strictly positive.
constexpr double kSmallestPositive = std::numeric_limits<double>::denorm_min();

constexpr std::size_t kPoseSlot = 0;
constexpr auto kPoseLength = static_cast<std::int64_t>(kPoseElements);  // [x, y, z, qx, qy, qz, qw]

// The shortest text that reads back as the same double, so a message never shows "0.1 must be >= 0.1".
std::string FormatNumber(double value) {
  char buffer[64];
  const std::to_chars_result result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

bool IsPositiveFinite(double value) { return std::isfinite(value) && value > 0.0; }

// The checks of RateLimiterConfig::Validate; `prefix` says who is validating, so a node can name itself.
void ValidateConfig(const RateLimiterConfig& config, std::string_view prefix) {
  const std::pair<const char*, double> positive_fields[] = {
      {"max_linear_velocity", config.max_linear_velocity}, {"max_angular_velocity", config.max_angular_velocity},
      {"max_joint_velocity", config.max_joint_velocity},   {"nominal_dt", config.nominal_dt},
      {"max_dt", config.max_dt},                           {"min_dt", config.min_dt},
  };
  for (const auto& [field, value] : positive_fields) {
    TB_THROW_UNLESS(IsPositiveFinite(value), prefix, field, " must be finite and > 0, got ", FormatNumber(value));
  }
  for (const auto& [joint, limit] : config.joint_velocity_overrides) {
    TB_THROW_UNLESS(IsPositiveFinite(limit), prefix, "joint_velocity_overrides['", joint,
                    "'] must be finite and > 0, got ", FormatNumber(limit));
  }
  TB_THROW_UNLESS(config.min_dt <= config.nominal_dt && config.nominal_dt <= config.max_dt, prefix,
                  "require min_dt <= nominal_dt <= max_dt, got min_dt ", FormatNumber(config.min_dt),
                  ", nominal_dt ", FormatNumber(config.nominal_dt), ", max_dt ", FormatNumber(config.max_dt));

  struct RejectRule {
    const char* reject_field;
    const std::optional<double>& reject;
    const char* clamp_field;
    double clamp;
  };
  const RejectRule reject_rules[] = {
      {"reject_linear_velocity", config.reject_linear_velocity, "max_linear_velocity", config.max_linear_velocity},
      {"reject_angular_velocity", config.reject_angular_velocity, "max_angular_velocity",
       config.max_angular_velocity},
      {"reject_joint_velocity", config.reject_joint_velocity, "max_joint_velocity", config.max_joint_velocity},
  };
  for (const RejectRule& rule : reject_rules) {
    if (!rule.reject.has_value()) continue;
    const double reject = *rule.reject;
    TB_THROW_UNLESS(IsPositiveFinite(reject), prefix, rule.reject_field, " must be finite and > 0, got ",
                    FormatNumber(reject));
    // A threshold below the clamp limit would refuse motion the clamp band exists to allow.
    TB_THROW_UNLESS(reject >= rule.clamp, prefix, "require ", rule.reject_field, " >= ", rule.clamp_field, ", got ",
                    rule.reject_field, " ", FormatNumber(reject), " and ", rule.clamp_field, " ",
                    FormatNumber(rule.clamp));
  }
  if (config.reject_joint_velocity.has_value()) {
    for (const auto& [joint, limit] : config.joint_velocity_overrides) {
      TB_THROW_UNLESS(*config.reject_joint_velocity >= limit, prefix,
                      "require reject_joint_velocity >= joint_velocity_overrides['", joint,
                      "'], got reject_joint_velocity ", FormatNumber(*config.reject_joint_velocity), " and ",
                      FormatNumber(limit));
    }
  }
  TB_THROW_UNLESS(!config.max_consecutive_rejections.has_value() || *config.max_consecutive_rejections >= 1, prefix,
                  "max_consecutive_rejections must be unset or >= 1, got ",
                  config.max_consecutive_rejections.value_or(0));
}

// The rotation angle (rad) between two unit quaternions, whichever hemisphere each is on.
double GeodesicAngle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return 2.0 * std::acos(std::min(1.0, std::abs(a.dot(b))));
}

// Adds a tunable limit bounded to (0, +inf) whose sync function stores the value in `target`.
template <typename Target>
void AddLimitParameter(ParameterState& parameters, std::string name, std::string description, double value,
                       Target* target) {
  parameters.Add(ParameterSpec::Float(std::move(name), std::move(description), value, kSmallestPositive),
                 [target](const ParameterValue& v) { *target = std::get<double>(v); });
}

}  // namespace

void RateLimiterConfig::Validate() const { ValidateConfig(*this, "RateLimiterConfig::Validate(): "); }

double ClampedDt(std::optional<std::int64_t> prev_ns, std::int64_t now_ns, const RateLimiterConfig& config) {
  if (!prev_ns.has_value() || now_ns <= *prev_ns) return config.nominal_dt;
  // Unsigned arithmetic: the difference of two int64 stamps may not fit an int64, but it always fits a uint64.
  const std::uint64_t delta_ns = static_cast<std::uint64_t>(now_ns) - static_cast<std::uint64_t>(*prev_ns);
  const double delta = static_cast<double>(delta_ns) * 1e-9;
  // min/max rather than std::clamp, which is undefined when called with an unvalidated min_dt > max_dt.
  return std::min(std::max(delta, config.min_dt), config.max_dt);
}

Eigen::Vector3d LimitPositionStep(const Eigen::Vector3d& previous, const Eigen::Vector3d& target, double max_step) {
  const Eigen::Vector3d delta = target - previous;
  const double distance = delta.norm();
  if (distance <= max_step || distance == 0.0) return target;
  return previous + delta * (max_step / distance);
}

Eigen::Quaterniond LimitOrientationStep(const Eigen::Quaterniond& previous, const Eigen::Quaterniond& target,
                                        double max_angle) {
  // The relative rotation in previous's body frame, on the w >= 0 hemisphere so the arc is the short one.
  Eigen::Quaterniond relative = previous.conjugate() * target;
  if (relative.w() < 0.0) relative.coeffs() = -relative.coeffs();
  const double sin_half = relative.vec().norm();
  const double angle = 2.0 * std::atan2(sin_half, relative.w());
  Eigen::Quaterniond composed;
  if (angle <= max_angle || angle < kMinAngle) {
    // previous ⊗ relative rather than target itself: it is target on previous's hemisphere.
    composed = previous * relative;
  } else {
    composed = previous * Eigen::Quaterniond(Eigen::AngleAxisd(max_angle, relative.vec() / sin_half));
  }
  // Renormalise: the result is the next frame's `previous`, and the norm of previous ⊗ (previous⁻¹ ⊗ target) is
  // |previous|², so without this the deviation from unit squares every frame and overflows float32 in ~60 frames.
  const double norm = composed.norm();
  if (!std::isfinite(norm) || norm < kMinQuaternionNorm) return previous;
  return Eigen::Quaterniond(composed.coeffs() / norm);
}

// ---- RateLimiterLatch ----

namespace internal {

bool RateLimiterLatch::BeginFrame(const ComputeContext& context, const GroupBuffer& input) {
  if (context.reset) {
    // A fresh episode: clamping against the stale pre-reset command would slew the arm across the workspace.
    latched_ = false;
    last_time_ns_.reset();
    rejections_ = 0;
  }
  return input.present();  // absent: a dropped frame, the last command holds and the time baseline stays
}

void RateLimiterLatch::Latch(std::int64_t now_ns) {
  latched_ = true;
  last_time_ns_ = now_ns;
  rejections_ = 0;
}

double RateLimiterLatch::Dt(std::int64_t now_ns, const RateLimiterConfig& config) const {
  return ClampedDt(last_time_ns_, now_ns, config);
}

bool RateLimiterLatch::ShouldReject(bool anomalous, const std::optional<int>& cap) {
  if (anomalous) {
    ++rejections_;
    // Refuse the frame and advance nothing, as for a dropped frame.
    if (!cap.has_value() || rejections_ <= *cap) return true;
    // The cap tripped: the far input persists, so it is a new target rather than a glitch. Accept it, clamped.
  }
  rejections_ = 0;
  return false;
}

}  // namespace internal

// ---- EePoseRateLimiter ----

EePoseRateLimiter::EePoseRateLimiter(std::string name, RateLimiterConfig config)
    : Node(std::move(name)), config_(std::move(config)) {
  ValidateConfig(config_, "EePoseRateLimiter(): node '" + this->name() + "': ");
  const GroupType pose_group("ee_pose", {SlotType::Array("pose", DType::kFloat32, {kPoseLength})});
  AddInput(std::string(kEePoseInput), pose_group, /*optional=*/true);
  // Optional, unlike upstream: absent until the first valid frame (see the header).
  AddOutput(std::string(kEePoseOutput), pose_group, /*optional=*/true);

  ParameterState& parameters = this->parameters();
  AddLimitParameter(parameters, "max_linear_velocity", "largest speed of the emitted position (m/s)",
                    config_.max_linear_velocity, &config_.max_linear_velocity);
  AddLimitParameter(parameters, "max_angular_velocity", "largest angular speed of the emitted orientation (rad/s)",
                    config_.max_angular_velocity, &config_.max_angular_velocity);
  if (config_.reject_linear_velocity.has_value()) {
    AddLimitParameter(parameters, "reject_linear_velocity", "input speed above which a frame is refused (m/s)",
                      *config_.reject_linear_velocity, &config_.reject_linear_velocity);
  }
  if (config_.reject_angular_velocity.has_value()) {
    AddLimitParameter(parameters, "reject_angular_velocity",
                      "input angular speed above which a frame is refused (rad/s)", *config_.reject_angular_velocity,
                      &config_.reject_angular_velocity);
  }
}

bool EePoseRateLimiter::IsAnomalous(const Eigen::Vector3d& position,
                                    const std::optional<Eigen::Quaterniond>& orientation, double dt) const {
  // Against the last accepted *input*: the emitted pose lags a far target by design, and measuring against it
  // would mistake bounded catch-up for an anomaly.
  if (config_.reject_linear_velocity.has_value() &&
      (position - last_input_position_).norm() > *config_.reject_linear_velocity * dt) {
    return true;
  }
  return config_.reject_angular_velocity.has_value() && orientation.has_value() &&
         GeodesicAngle(*orientation, last_input_orientation_) > *config_.reject_angular_velocity * dt;
}

void EePoseRateLimiter::EmitLast(GroupBuffer& output) const {
  if (!latch_.latched()) return;  // nothing emitted yet: the output stays absent
  WritePose(last_position_, last_orientation_, output.mutable_array<float>(kPoseSlot));
}

void EePoseRateLimiter::Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) {
  if (latch_.BeginFrame(context, inputs[0])) Update(inputs[0], context.graph_time.real_time_ns);
  EmitLast(outputs[0]);
}

void EePoseRateLimiter::Update(const GroupBuffer& input, std::int64_t now_ns) {
  const std::span<const float> pose = input.array<float>(kPoseSlot);
  const Eigen::Vector3d position(pose[0], pose[1], pose[2]);
  if (!position.allFinite()) return;  // as an absent frame
  const std::optional<Eigen::Quaterniond> orientation = ReadQuaternion(pose.subspan(3, 4));  // [qx, qy, qz, qw]

  if (!latch_.latched()) {
    if (!orientation.has_value()) return;  // nothing sane to latch: stay absent
    latch_.Latch(now_ns);
    last_position_ = position;
    last_orientation_ = *orientation;
    last_input_position_ = position;
    last_input_orientation_ = *orientation;
    return;
  }

  const double dt = latch_.Dt(now_ns, config_);
  if (latch_.ShouldReject(IsAnomalous(position, orientation, dt), config_.max_consecutive_rejections)) return;

  last_position_ = LimitPositionStep(last_position_, position, config_.max_linear_velocity * dt);
  if (orientation.has_value()) {
    last_orientation_ =
        LimitOrientationStep(last_orientation_, *orientation, config_.max_angular_velocity * dt);
    last_input_orientation_ = *orientation;
  }
  last_input_position_ = position;
  latch_.Accept(now_ns);
}

// ---- JointRateLimiter ----

JointRateLimiter::JointRateLimiter(std::string name, std::vector<std::string> joint_names, RateLimiterConfig config)
    : Node(std::move(name)), joint_names_(std::move(joint_names)), config_(std::move(config)) {
  const std::string prefix = "JointRateLimiter(): node '" + this->name() + "': ";
  TB_THROW_UNLESS(!joint_names_.empty(), prefix, "joint_names is empty");
  for (std::size_t i = 0; i < joint_names_.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      TB_THROW_UNLESS(joint_names_[i] != joint_names_[j], prefix, "joint '", joint_names_[i],
                      "' is listed twice in joint_names");
    }
  }
  for (const auto& [joint, limit] : config_.joint_velocity_overrides) {
    TB_THROW_UNLESS(std::find(joint_names_.begin(), joint_names_.end(), joint) != joint_names_.end(), prefix,
                    "joint_velocity_overrides names '", joint, "', which is not one of the joints ",
                    FormatNameList(joint_names_));
  }
  ValidateConfig(config_, prefix);

  const std::size_t n = joint_names_.size();
  limits_.resize(n);
  has_override_.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const auto override_it = config_.joint_velocity_overrides.find(joint_names_[i]);
    has_override_[i] = override_it != config_.joint_velocity_overrides.end() ? 1 : 0;
    limits_[i] = has_override_[i] != 0 ? override_it->second : config_.max_joint_velocity;
  }
  last_targets_.assign(n, 0.0);
  last_input_targets_.assign(n, 0.0);
  scratch_.assign(n, 0.0);

  const GroupType targets_group = GroupType::NamedScalars("joint_targets", joint_names_);
  AddInput(std::string(kJointTargetsInput), targets_group, /*optional=*/true);
  // Optional, unlike upstream: absent until the first valid frame (see the header).
  AddOutput(std::string(kJointTargetsOutput), targets_group, /*optional=*/true);

  ParameterState& parameters = this->parameters();
  parameters.Add(ParameterSpec::Float("max_joint_velocity",
                                      "largest speed of each joint without an override (rad/s or m/s)",
                                      config_.max_joint_velocity, kSmallestPositive),
                 [this](const ParameterValue& v) {
                   config_.max_joint_velocity = std::get<double>(v);
                   for (std::size_t i = 0; i < limits_.size(); ++i) {
                     if (has_override_[i] == 0) limits_[i] = config_.max_joint_velocity;
                   }
                 });
  for (std::size_t i = 0; i < n; ++i) {
    if (has_override_[i] == 0) continue;
    AddLimitParameter(parameters, "max_joint_velocity." + joint_names_[i],
                      "largest speed of '" + joint_names_[i] + "' (rad/s or m/s)", limits_[i], &limits_[i]);
  }
  if (config_.reject_joint_velocity.has_value()) {
    AddLimitParameter(parameters, "reject_joint_velocity",
                      "input joint speed above which a whole frame is refused (rad/s or m/s)",
                      *config_.reject_joint_velocity, &config_.reject_joint_velocity);
  }
}

void JointRateLimiter::EmitLast(GroupBuffer& output) const {
  if (!latch_.latched()) return;  // nothing emitted yet: the output stays absent
  for (std::size_t i = 0; i < last_targets_.size(); ++i) output.set_float(i, last_targets_[i]);
}

void JointRateLimiter::Compute(const NodeInputs& inputs, NodeOutputs& outputs, const ComputeContext& context) {
  if (latch_.BeginFrame(context, inputs[0])) Update(inputs[0], context.graph_time.real_time_ns);
  EmitLast(outputs[0]);
}

void JointRateLimiter::Update(const GroupBuffer& input, std::int64_t now_ns) {
  const std::size_t n = scratch_.size();
  for (std::size_t i = 0; i < n; ++i) {
    scratch_[i] = input.float_at(i);
    if (!std::isfinite(scratch_[i])) return;  // as an absent frame
  }

  if (!latch_.latched()) {
    latch_.Latch(now_ns);
    std::copy(scratch_.begin(), scratch_.end(), last_targets_.begin());
    std::copy(scratch_.begin(), scratch_.end(), last_input_targets_.begin());
    return;
  }

  const double dt = latch_.Dt(now_ns, config_);
  bool anomalous = false;
  if (config_.reject_joint_velocity.has_value()) {
    // Against the last accepted input, as the EE limiter.
    const double max_input_step = *config_.reject_joint_velocity * dt;
    for (std::size_t i = 0; i < n && !anomalous; ++i) {
      anomalous = std::abs(scratch_[i] - last_input_targets_[i]) > max_input_step;
    }
  }
  if (latch_.ShouldReject(anomalous, config_.max_consecutive_rejections)) return;

  for (std::size_t i = 0; i < n; ++i) {
    const double max_step = limits_[i] * dt;
    const double delta = scratch_[i] - last_targets_[i];
    // Within reach, the target itself: last + (target - last) can be an ulp away from the target.
    last_targets_[i] = std::abs(delta) <= max_step ? scratch_[i]
                                                   : last_targets_[i] + std::min(std::max(delta, -max_step), max_step);
    last_input_targets_[i] = scratch_[i];
  }
  latch_.Accept(now_ns);
}

}  // namespace tb::retarget
